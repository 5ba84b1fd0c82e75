// `process` on one small synthetic slap shot (made once per test process): the CPU backend
// against the truth, the GPU backend against the CPU's angles (bounds at what is reached), an
// interrupted run resumed to the same result, and frames that cannot be read reported and
// skipped while the rest is processed.
#include <gtest/gtest.h>
#include <unistd.h>

#include <nlohmann/json.hpp>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>

#include "analysis/evaluate.h"
#include "capture/shot.h"
#include "geometry/files.h"
#include "pipeline/process_shot.h"
#include "runtime_gpu_test.h"
#include "stick_template/stick_template.h"
#include "synth/synthesize.h"

namespace sb {
namespace {

namespace fs = std::filesystem;

fs::path scratch() { return fs::path(STICKBEND_TEST_TMP) / ("pipeline_" + std::to_string(::getpid())); }

// 36 frames around the peak of a slap shot (the bend starts at frame 0 and peaks at 16).
struct TestShot {
  fs::path dir;
  StickTemplate stick;
};
const TestShot& test_shot() {
  static const TestShot shot = [] {
    TestShot s;
    s.dir = scratch() / "shot";
    fs::remove_all(scratch());
    synth::SynthOptions o;
    o.frames = 36;
    o.seed = 7;
    o.samples_per_pixel = 1;
    synth::synthesize_shot(o, s.dir);
    s.stick = load_template(s.dir / "truth" / "template");
    return s;
  }();
  return shot;
}

class Cleanup : public ::testing::Environment {
 public:
  void TearDown() override { fs::remove_all(scratch()); }
};
const auto* cleanup = ::testing::AddGlobalTestEnvironment(new Cleanup);

nlohmann::json read_json(const fs::path& path) {
  std::ifstream in(path);
  nlohmann::json j;
  in >> j;
  return j;
}

// The CPU run every other test compares with, made once.
const fs::path& cpu_result() {
  static const fs::path out = [] {
    const fs::path dir = scratch() / "cpu";
    const ProcessSummary s = process_shot(test_shot().dir, test_shot().stick, dir, {});
    std::cout << "cpu: " << s.frames << " frames in " << s.seconds << " s, median total "
              << (s.median_ms.count("total") ? s.median_ms.at("total") : 0.0) << " ms per frame\n";
    for (const std::string& f : s.failures) std::cout << "  " << f << "\n";
    return dir;
  }();
  return out;
}

TEST(Process, CpuBackendMatchesTheTruth) {
  const ShotEvaluation e = evaluate_reconstruction(cpu_result(), test_shot().dir);
  std::cout << "max bend A-B " << e.max_angle_ab_deg << " (true " << e.truth_max_angle_ab_deg << ", error "
            << e.max_angle_ab_error_deg << ") deg, A-C " << e.max_angle_ac_deg << " (true " << e.truth_max_angle_ac_deg
            << ", error " << e.max_angle_ac_error_deg << ") deg; mean shaft RMS " << e.mean_shaft_rms_mm
            << " mm, blade " << e.mean_blade_rms_mm << " mm, failed " << e.failed_frames << "\n";
  EXPECT_EQ(e.failed_frames, 0);
  // Issue 7's 1.0 degree and 5 mm (asked of 60-frame shots; this one is 36 frames from the
  // start of the bend, half of them the release, where the stick springs back up to 7 degrees
  // a frame). Measured -0.88 (A-B) and -0.47 (A-C) degrees, 3.34 mm with the bend search
  // (without it -0.73, -0.51 and 5.69 mm: 12 to 20 mm shaft RMS on release frames 18 to 23,
  // so the bounds were 1.2 degrees and 6 mm).
  EXPECT_LE(std::abs(e.max_angle_ab_error_deg), 1.0);
  EXPECT_LE(std::abs(e.max_angle_ac_error_deg), 1.0);
  EXPECT_LE(e.mean_shaft_rms_mm, 5.0);

  // The result directory is complete and consistent.
  const nlohmann::json report = read_json(cpu_result() / "report.json");
  EXPECT_TRUE(report.at("complete").get<bool>());
  EXPECT_EQ(report.at("frames").size(), 36u);
  for (const char* stage : {"stereo", "motion_mask", "icp", "prune", "medial_axis", "curve", "fem", "total"})
    EXPECT_GT(report.at("median_ms").at(stage).get<double>(), 0.0) << stage;
  for (const char* file : {"angles.csv", "markers.csv", "curves.csv", "bend.png", "meshes/000035.ply",
                           "clouds/000035.ply", "strain/000035.csv", "template/template.json"})
    EXPECT_TRUE(fs::exists(cpu_result() / file)) << file;
}

class ProcessGpu : public gpu::testing::GpuTest {};

TEST_F(ProcessGpu, SameAnglesAsTheCpuBackend) {
  ProcessOptions o;
  o.backend = Backend::gpu;
  o.context = &context();
  o.end_frame = 12;  // lavapipe runs the GPU stages at about 3 s a frame
  const fs::path out = scratch() / "gpu";
  const ProcessSummary s = process_shot(test_shot().dir, test_shot().stick, out, o);
  std::cout << "gpu (" << s.device << ", " << s.bend_solver << "): median total " << s.median_ms.at("total")
            << " ms per frame\n";
  EXPECT_EQ(s.failed_frames, 0);
  const auto cpu = read_json(cpu_result() / "report.json").at("frames");
  const auto gpu = read_json(out / "report.json").at("frames");
  ASSERT_EQ(gpu.size(), 12u);
  double worst = 0;
  for (std::size_t k = 0; k < gpu.size(); ++k) {
    ASSERT_TRUE(gpu[k].at("ok").get<bool>()) << gpu[k].at("failure");
    for (const char* angle : {"angle_ab_deg", "angle_ac_deg"})
      worst = std::max(worst, std::abs(gpu[k].at(angle).get<double>() - cpu[k].at(angle).get<double>()));
  }
  std::cout << "largest per-frame angle difference gpu - cpu: " << worst << " deg\n";
  // Issue 7's 0.1 degree. The GPU's searches pick the triangles, both backends finish them and
  // sum in double, so the two follow the same track: measured 0 (with the GPU's float output,
  // 0.27; the tracks parted where the stick bends fastest).
  EXPECT_LE(worst, 0.1);
}

TEST(Process, ResumeContinuesWhereTheRunStopped) {
  const fs::path out = scratch() / "resumed";
  ProcessOptions first;
  first.end_frame = 12;
  process_shot(test_shot().dir, test_shot().stick, out, first);
  EXPECT_THROW(process_shot(test_shot().dir, test_shot().stick, out, {}), FileError) << "an existing result needs --resume";
  ProcessOptions rest;
  rest.resume = true;
  const ProcessSummary s = process_shot(test_shot().dir, test_shot().stick, out, rest);
  EXPECT_EQ(s.resumed_frames, 12);
  EXPECT_EQ(s.frames, 36);
  const auto whole = read_json(cpu_result() / "report.json").at("frames");
  const auto resumed = read_json(out / "report.json").at("frames");
  ASSERT_EQ(resumed.size(), whole.size());
  // The resumed frames start from the shape in meshes/ (doubles) and the ICP move in report.json:
  // the CPU backend gives the same result as the uninterrupted run.
  for (std::size_t k = 0; k < whole.size(); ++k)
    EXPECT_NEAR(resumed[k].at("angle_ac_deg").get<double>(), whole[k].at("angle_ac_deg").get<double>(), 1e-9) << k;
}

TEST(Process, UnreadableFramesAreSkippedAndReported) {
  const fs::path shot = scratch() / "damaged";
  fs::copy(test_shot().dir, shot, fs::copy_options::recursive);
  fs::remove(shot / "cam1" / "000010.png");
  { std::ofstream(shot / "cam0" / "000020.png", std::ios::trunc) << "not a png"; }
  ProcessOptions o;
  o.end_frame = 24;
  const ProcessSummary s = process_shot(shot, test_shot().stick, scratch() / "damaged_out", o);
  ASSERT_EQ(s.failures.size(), 2u);
  EXPECT_NE(s.failures[0].find("frame 10"), std::string::npos) << s.failures[0];
  EXPECT_NE(s.failures[1].find("frame 20"), std::string::npos) << s.failures[1];
  EXPECT_EQ(s.frames, 24);
  EXPECT_FALSE(fs::exists(scratch() / "damaged_out" / "meshes" / "000010.ply"));
  EXPECT_TRUE(fs::exists(scratch() / "damaged_out" / "meshes" / "000011.ply"));
  EXPECT_TRUE(fs::exists(scratch() / "damaged_out" / "meshes" / "000023.ply"));
}

TEST(Process, CalibrationOfAnotherImageSizeIsAnError) {
  const fs::path shot = scratch() / "wrong_calibration";
  fs::copy(test_shot().dir, shot, fs::copy_options::recursive);
  std::ifstream in(shot / "calibration.yml");
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  in.close();
  const auto at = text.find("image_width");
  ASSERT_NE(at, std::string::npos);
  const auto end = text.find('\n', at);
  text.replace(at, end - at, "image_width: 640");
  std::ofstream(shot / "calibration.yml", std::ios::trunc) << text;
  try {
    process_shot(shot, test_shot().stick, scratch() / "wrong_calibration_out", {});
    FAIL() << "expected an error";
  } catch (const FileError& e) {
    EXPECT_NE(std::string(e.what()).find("640"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(fs::exists(scratch() / "wrong_calibration_out" / "report.json"));
}

}  // namespace
}  // namespace sb
