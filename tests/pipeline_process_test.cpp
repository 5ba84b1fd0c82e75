// `process` on a small synthetic slap shot: the CPU backend against the truth over the whole
// shot; on its first 10 frames, the GPU backend against the CPU's angles, an interrupted run
// resumed to the same result, and frames that cannot be read reported and skipped while the rest
// is processed.
#include <gtest/gtest.h>
#include <unistd.h>

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iostream>
#include <optional>
#include <tuple>

#include "analysis/evaluate.h"
#include "capture/shot.h"
#include "geometry/files.h"
#include "pipeline/process_shot.h"
#include "reconstruction/motion_mask.h"
#include "reconstruction/stereo.h"
#include "runtime_gpu_test.h"
#include "stick_template/stick_template.h"
#include "synth/synthesize.h"

namespace sb {
namespace {

namespace fs = std::filesystem;

fs::path scratch() { return fs::path(STICKBEND_TEST_TMP) / ("pipeline_" + std::to_string(::getpid())); }

// A slap shot of seed 7 at one sample a pixel (the bend starts at frame 0 and peaks at 16), on
// the synthetic preset's rig unless another is given.
struct TestShot {
  fs::path dir;
  StickTemplate stick;
};
TestShot make_shot(const std::string& name, int frames, std::optional<int> peak_frame, std::uint64_t seed = 7,
                   const synth::RigParams& rig = {}) {
  static const auto stale = fs::remove_all(scratch());  // what an earlier process of this pid left
  (void)stale;
  TestShot s;
  s.dir = scratch() / name;
  synth::SynthOptions o;
  o.frames = frames;
  o.peak_frame = peak_frame;
  o.seed = seed;
  o.rig = rig;
  o.samples_per_pixel = 1;
  synth::synthesize_shot(o, s.dir);
  s.stick = load_template(s.dir / "truth" / "template");
  return s;
}
// All 36 frames: the rise, the peak and the release, for the accuracy against the truth.
const TestShot& test_shot() {
  static const TestShot shot = make_shot("shot", 36, std::nullopt);
  return shot;
}
// Its first 10 frames, image for image (the rise to about half the peak), for the tests of
// behaviour: the GPU backend, resume, damaged frames. ctest runs each test in its own process,
// so each makes what it uses.
constexpr int kShortFrames = 10;
const TestShot& short_shot() {
  static const TestShot shot = make_shot("short_shot", kShortFrames, 16);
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

// A CPU run of the shot, which the other backends and runs are compared with.
fs::path cpu_result(const TestShot& shot) {
  const fs::path dir = shot.dir.string() + "_cpu";
  if (fs::exists(dir / "report.json")) return dir;
  const ProcessSummary s = process_shot(shot.dir, shot.stick, dir, {});
  std::cout << "cpu: " << s.frames << " frames in " << s.seconds << " s, median total "
            << (s.median_ms.count("total") ? s.median_ms.at("total") : 0.0) << " ms per frame\n";
  for (const std::string& f : s.failures) std::cout << "  " << f << "\n";
  return dir;
}

TEST(Process, CpuBackendMatchesTheTruth) {
  const fs::path result = cpu_result(test_shot());
  const ShotEvaluation e = evaluate_reconstruction(result, test_shot().dir);
  std::cout << "max bend A-B " << e.max_angle_ab_deg << " (true " << e.truth_max_angle_ab_deg << ", error "
            << e.max_angle_ab_error_deg << ") deg, A-C " << e.max_angle_ac_deg << " (true " << e.truth_max_angle_ac_deg
            << ", error " << e.max_angle_ac_error_deg << ") deg; mean shaft RMS " << e.mean_shaft_rms_mm
            << " mm, blade " << e.mean_blade_rms_mm << " mm, failed " << e.failed_frames << "\n";
  EXPECT_EQ(e.failed_frames, 0);
  // Issue 7's 1.0 degree and 5 mm (asked of 60-frame shots; this one is 36 frames from the
  // start of the bend, half of them the release, where the stick springs back up to 7 degrees
  // a frame). The bend search keeps the release frames within them (README, "How process
  // follows the bend").
  EXPECT_LE(std::abs(e.max_angle_ab_error_deg), 1.0);
  EXPECT_LE(std::abs(e.max_angle_ac_error_deg), 1.0);
  EXPECT_LE(e.mean_shaft_rms_mm, 5.0);

  // The result directory is complete and consistent.
  const nlohmann::json report = read_json(result / "report.json");
  EXPECT_TRUE(report.at("complete").get<bool>());
  EXPECT_EQ(report.at("frames").size(), 36u);
  for (const char* stage : {"stereo", "motion_mask", "icp", "prune", "medial_axis", "curve", "fem", "total"})
    EXPECT_GT(report.at("median_ms").at(stage).get<double>(), 0.0) << stage;
  for (const char* file : {"angles.csv", "markers.csv", "curves.csv", "bend.png", "meshes/000035.ply",
                           "clouds/000035.ply", "strain/000035.csv", "template/template.json"})
    EXPECT_TRUE(fs::exists(result / file)) << file;

  // Every frame is rated, in report.json, angles.csv and eval alike (pipeline/frame_quality.h).
  int doubtful = 0;
  for (const nlohmann::json& f : report.at("frames")) {
    const std::string q = f.at("quality").get<std::string>();
    EXPECT_TRUE(q == "ok" || q == "doubtful") << "frame " << f.at("frame") << ": " << q;
    EXPECT_EQ(f.at("quality_reasons").empty(), q == "ok") << "frame " << f.at("frame");
    EXPECT_TRUE(f.at("checks").contains("bend_rate_deg_s"));
    doubtful += q == "doubtful";
  }
  EXPECT_EQ(report.at("doubtful_frames").get<int>(), doubtful);
  EXPECT_EQ(e.doubtful_frames, doubtful);
  std::ifstream angles(result / "angles.csv");
  std::string header;
  std::getline(angles, header);
  EXPECT_EQ(header, "frame,time_s,angle_ab_deg,angle_ac_deg,tip_deflection_mm,quality");
  std::cout << doubtful << " doubtful frames; largest angle error of a frame rated ok " << e.worst_ok_angle_error_deg
            << " deg, rated doubtful " << e.worst_doubtful_angle_error_deg << " deg\n";
  // No frame rated ok is far off (1.53 degrees at most here; the spring-back frames 3 degrees
  // off are doubtful: their butt end is off the cloud).
  EXPECT_LE(e.worst_ok_angle_error_deg, 2.0);
}

// Issue 19 item 4: a rig unlike the preset's, its cameras 1.3 m apart (0.7), toed in more, 2.6 m
// above the ice (0.9) and 3.2 m off (2.7). The first frames' disparity window, over the working
// depth of 1.8 to 4.5 m, is 448 px wide, and the stick lies within that many columns of the
// image's left side: until the crops were widened past the image, SGBM left it unmatched there
// (every frame of this shot failed) and crashed inside OpenCV on a crop narrower than the
// window. 12 frames of the rise, seed 8 (the README's table uses seeds no test uses).
TEST(Process, AWideRigFromAboveMatchesTheTruth) {
  synth::RigParams rig;
  rig.baseline_m = 1.3;
  rig.height_m = 2.6;
  rig.distance_m = 3.2;
  rig.azimuth_deg = 60;
  const TestShot shot = make_shot("above", 12, 20, 8, rig);
  const fs::path result = shot.dir.string() + "_cpu";
  const ProcessSummary s = process_shot(shot.dir, shot.stick, result, {});
  const ShotEvaluation e = evaluate_reconstruction(result, shot.dir);
  std::cout << "max bend A-B error " << e.max_angle_ab_error_deg << ", A-C " << e.max_angle_ac_error_deg
            << " deg; mean shaft RMS " << e.mean_shaft_rms_mm << " mm; failed " << e.failed_frames << ", doubtful "
            << e.doubtful_frames << "\n";
  EXPECT_EQ(s.failed_frames, 0);
  EXPECT_EQ(e.failed_frames, 0);
  EXPECT_LE(std::abs(e.max_angle_ab_error_deg), 1.0);  // -0.32 measured
  EXPECT_LE(std::abs(e.max_angle_ac_error_deg), 1.0);  // -0.11
  EXPECT_LE(e.mean_shaft_rms_mm, 6.0);                 // 4.85
}

class ProcessGpu : public gpu::testing::GpuTest {
 protected:
  ProcessOptions gpu_backend() {
    ProcessOptions o;
    o.backend = Backend::gpu;
    o.context = &context();
    return o;
  }
};

// The accuracy asked of both backends on the short shot: 1.0 degree and 5 mm of the truth.
void expect_within_the_accuracy_bounds(const fs::path& out) {
  const ShotEvaluation e = evaluate_reconstruction(out, short_shot().dir);
  std::cout << "max bend error A-B " << e.max_angle_ab_error_deg << ", A-C " << e.max_angle_ac_error_deg
            << " deg; mean shaft RMS " << e.mean_shaft_rms_mm << " mm\n";
  EXPECT_LE(std::abs(e.max_angle_ab_error_deg), 1.0);
  EXPECT_LE(std::abs(e.max_angle_ac_error_deg), 1.0);
  EXPECT_LE(e.mean_shaft_rms_mm, 5.0);
}

TEST_F(ProcessGpu, SameAnglesAsTheCpuBackend) {
  const ProcessOptions o = gpu_backend();
  const fs::path out = scratch() / "gpu";
  const ProcessSummary s = process_shot(short_shot().dir, short_shot().stick, out, o);
  std::cout << "gpu (" << s.device << ", " << s.bend_solver << "): median total " << s.median_ms.at("total")
            << " ms per frame\n";
  // By default the GPU solver on a GPU, the CPU reference on a CPU device (lavapipe).
  EXPECT_EQ(s.bend_solver, context().device().type == "cpu" ? "cpu-ldlt" : "gpu-pcg");
  EXPECT_EQ(s.failed_frames, 0);
  const auto cpu = read_json(cpu_result(short_shot()) / "report.json").at("frames");
  const auto gpu = read_json(out / "report.json").at("frames");
  ASSERT_EQ(gpu.size(), static_cast<std::size_t>(kShortFrames));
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

// The bend step on the GPU solver (the default on a GPU; asked for here, on lavapipe) answers to
// the truth as the CPU reference does, and report.json says which solver ran.
TEST_F(ProcessGpu, GpuBendSolverFollowsTheTruth) {
  ProcessOptions o = gpu_backend();
  o.pipeline.bend_solver = BendSolverChoice::gpu;
  const fs::path out = scratch() / "gpu_fem";
  const ProcessSummary s = process_shot(short_shot().dir, short_shot().stick, out, o);
  std::cout << "gpu (" << s.device << ", " << s.bend_solver << "): median fem " << s.median_ms.at("fem")
            << " ms, total " << s.median_ms.at("total") << " ms per frame\n";
  EXPECT_EQ(read_json(out / "report.json").at("bend_solver").get<std::string>(), "gpu-pcg");
  EXPECT_EQ(s.failed_frames, 0);
  expect_within_the_accuracy_bounds(out);  // -0.41 / -0.37 deg, 2.28 mm measured
}

// A GPU bend solve that does not converge is solved again by the CPU reference, and said so:
// here every one, the GPU solver capped at 3 iterations.
TEST_F(ProcessGpu, AGpuBendSolveThatStallsFallsBackToTheCpuReference) {
  ProcessOptions o = gpu_backend();
  o.pipeline.bend_solver = BendSolverChoice::gpu;
  o.pipeline.gpu_fem.max_iterations = 3;
  o.end_frame = 3;
  const fs::path out = scratch() / "gpu_fem_capped";
  const ProcessSummary s = process_shot(short_shot().dir, short_shot().stick, out, o);
  EXPECT_EQ(s.failed_frames, 0);
  const auto frames = read_json(out / "report.json").at("frames");
  ASSERT_EQ(frames.size(), 3u);
  for (const auto& frame : frames) {
    EXPECT_TRUE(frame.at("fem_converged").get<bool>()) << frame.at("frame");
    EXPECT_EQ(frame.at("fem_cpu_fallbacks").get<int>(), PipelineOptions{}.passes) << frame.at("frame");
  }
}

// The GPU backend with its own stereo (SGM on the device; `auto` keeps OpenCV SGBM on lavapipe)
// answers to the truth as the CPU backend does.
TEST_F(ProcessGpu, GpuStereoFollowsTheTruth) {
  ProcessOptions o = gpu_backend();
  o.pipeline.stereo_method = StereoMethod::sgm;
  // With the depth band (the default) and 8 paths, 69 s on lavapipe beside other tests: A-B
  // +0.16, A-C -0.21 deg, 2.98 mm (4 paths: about a minute, -0.43, -0.66 deg, 2.55 mm).
  const fs::path out = scratch() / "gpu_sgm";
  const ProcessSummary s = process_shot(short_shot().dir, short_shot().stick, out, o);
  std::cout << "gpu (" << s.device << ", stereo " << s.stereo << "): median stereo " << s.median_ms.at("stereo")
            << " ms, total " << s.median_ms.at("total") << " ms per frame\n";
  EXPECT_EQ(s.stereo, "sgm-gpu");
  const auto report = read_json(out / "report.json");
  EXPECT_EQ(report.at("stereo").get<std::string>(), "sgm-gpu");
  EXPECT_EQ(s.failed_frames, 0);
  // The GPU SGM's wait is one of the waits: host_ms must not leave it out twice.
  for (const auto& frame : report.at("frames")) {
    const double host_ms = frame.at("gpu_counters").at("host_ms").get<double>();
    EXPECT_GE(host_ms, 0.0) << "frame " << frame.at("frame");
    EXPECT_LE(host_ms, frame.at("ms").at("total").get<double>()) << "frame " << frame.at("frame");
  }
  expect_within_the_accuracy_bounds(out);
}

TEST(Process, ResumeContinuesWhereTheRunStopped) {
  const fs::path out = scratch() / "resumed";
  // Interrupted after its fourth frame, as a kill would leave it (report.json written each frame).
  struct Interrupted {};
  ProcessOptions first;
  first.progress = [](int done, int) {
    if (done == 4) throw Interrupted{};
  };
  EXPECT_THROW(process_shot(short_shot().dir, short_shot().stick, out, first), Interrupted);
  EXPECT_FALSE(read_json(out / "report.json").at("complete").get<bool>());
  EXPECT_THROW(process_shot(short_shot().dir, short_shot().stick, out, {}), FileError) << "an existing result needs --resume";
  ProcessOptions rest;
  rest.resume = true;
  const ProcessSummary s = process_shot(short_shot().dir, short_shot().stick, out, rest);
  EXPECT_EQ(s.resumed_frames, 4);
  EXPECT_EQ(s.frames, kShortFrames);
  const auto whole = read_json(cpu_result(short_shot()) / "report.json").at("frames");
  const auto resumed = read_json(out / "report.json").at("frames");
  ASSERT_EQ(resumed.size(), whole.size());
  // The resumed frames start from the shape in meshes/ (doubles) and the ICP move in report.json:
  // the CPU backend gives the same result as the uninterrupted run.
  for (std::size_t k = 0; k < whole.size(); ++k)
    EXPECT_NEAR(resumed[k].at("angle_ac_deg").get<double>(), whole[k].at("angle_ac_deg").get<double>(), 1e-9) << k;
}

TEST(Process, UnreadableFramesAreSkippedAndReported) {
  const fs::path shot = scratch() / "damaged";
  fs::copy(short_shot().dir, shot, fs::copy_options::recursive);
  { std::ofstream(shot / "cam1" / "000001.png", std::ios::trunc); }  // zero bytes
  fs::remove(shot / "cam1" / "000003.png");
  { std::ofstream(shot / "cam0" / "000007.png", std::ios::trunc) << "not a png"; }
  const ProcessSummary s = process_shot(shot, short_shot().stick, scratch() / "damaged_out", {});
  // Only the damaged frames (issue 14.7): frames 0 and 2, whose next frames cannot be read, compare
  // with the nearest readable frame instead.
  ASSERT_EQ(s.failures.size(), 3u) << ::testing::PrintToString(s.failures);
  EXPECT_NE(s.failures[0].find("frame 1"), std::string::npos) << s.failures[0];
  EXPECT_NE(s.failures[1].find("frame 3"), std::string::npos) << s.failures[1];
  EXPECT_NE(s.failures[2].find("frame 7"), std::string::npos) << s.failures[2];
  EXPECT_EQ(s.frames, kShortFrames);
  EXPECT_FALSE(fs::exists(scratch() / "damaged_out" / "meshes" / "000003.ply"));
  EXPECT_TRUE(fs::exists(scratch() / "damaged_out" / "meshes" / "000004.ply"));
  EXPECT_TRUE(fs::exists(scratch() / "damaged_out" / "meshes" / "000000.ply"));
  EXPECT_TRUE(fs::exists(scratch() / "damaged_out" / "meshes" / "000002.ply"));
  EXPECT_TRUE(fs::exists(scratch() / "damaged_out" / "meshes" / "000009.ply"));
  for (const int k : s.peak_may_be_in_failed_frames) EXPECT_TRUE(k == 1 || k == 3 || k == 7) << "not a failed frame: " << k;
}

TEST(Process, AFailedFirstFrameMayHoldThePeakAndIsNamed) {
  // A shot recorded from its peak (synth --peak-frame 0) fails its first frames: the maximum
  // of the rest is not the shot's, and the result says so.
  const fs::path shot = scratch() / "first_lost";
  fs::copy(short_shot().dir, shot, fs::copy_options::recursive);
  { std::ofstream(shot / "cam0" / "000000.png", std::ios::trunc) << "not a png"; }
  const ProcessSummary s = process_shot(shot, short_shot().stick, scratch() / "first_lost_out", {});
  ASSERT_FALSE(s.failures.empty());
  EXPECT_NE(s.failures[0].find("frame 0"), std::string::npos) << s.failures[0];
  ASSERT_FALSE(s.peak_may_be_in_failed_frames.empty());
  EXPECT_EQ(s.peak_may_be_in_failed_frames[0], 0);
  const nlohmann::json report = nlohmann::json::parse(std::ifstream(scratch() / "first_lost_out" / "report.json"));
  EXPECT_EQ(report.at("peak_may_be_in_failed_frames").get<std::vector<int>>(), s.peak_may_be_in_failed_frames);
}

// A shot recorded from its peak: the moving cloud is mostly the player there, so even right
// poses score under the global alignment's fitness bound. Where the stick's blade and shaft
// lie on the cloud the track starts anyway, that frame rated doubtful, and what it then
// reconstructs answers to the truth.
TEST(Process, AShotFromItsPeakStartsOnTheSticksCoverageFlagged) {
  const TestShot shot = make_shot("from_peak", 6, 0);
  ProcessOptions off;
  off.pipeline.covered_start.enabled = false;
  const ProcessSummary before = process_shot(shot.dir, shot.stick, scratch() / "from_peak_off", off);
  const ProcessSummary after = process_shot(shot.dir, shot.stick, scratch() / "from_peak_on", {});
  EXPECT_LT(after.failed_frames, before.failed_frames) << ::testing::PrintToString(after.failures);
  const nlohmann::json report = read_json(scratch() / "from_peak_on" / "report.json");
  const nlohmann::json* start = nullptr;
  for (const nlohmann::json& f : report.at("frames"))
    if (f.at("ok").get<bool>()) {
      start = &f;
      break;
    }
  ASSERT_NE(start, nullptr);
  EXPECT_EQ(start->at("quality"), "doubtful");
  EXPECT_NE(start->at("quality_reasons").dump().find("started on the stick's coverage"), std::string::npos)
      << start->at("quality_reasons");
  EXPECT_GT(start->at("checks").at("covered_start_fitness").get<double>(), 0);
  // The frames it then tracks are rated on their own checks; none rated ok may be wrong (more
  // than 2 degrees off, the README's "Frame quality" bar; the start itself was 1.9 off here).
  const ShotEvaluation e = evaluate_reconstruction(scratch() / "from_peak_on", shot.dir);
  int rated_ok = 0;
  for (const FrameEvaluation& f : e.frames)
    if (!f.failed && f.quality == "ok") {
      ++rated_ok;
      EXPECT_LT(std::max(std::abs(f.angle_ab_error_deg), std::abs(f.angle_ac_error_deg)), 2.0) << "frame " << f.frame;
    }
  EXPECT_GT(rated_ok, 0);
}

TEST(Process, CalibrationOfAnotherImageSizeIsAnError) {
  const fs::path shot = scratch() / "wrong_calibration";
  fs::copy(short_shot().dir, shot, fs::copy_options::recursive);
  std::ifstream in(shot / "calibration.yml");
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  in.close();
  const auto at = text.find("image_width");
  ASSERT_NE(at, std::string::npos);
  const auto end = text.find('\n', at);
  text.replace(at, end - at, "image_width: 640");
  std::ofstream(shot / "calibration.yml", std::ios::trunc) << text;
  try {
    process_shot(shot, short_shot().stick, scratch() / "wrong_calibration_out", {});
    FAIL() << "expected an error";
  } catch (const FileError& e) {
    EXPECT_NE(std::string(e.what()).find("640"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(fs::exists(scratch() / "wrong_calibration_out" / "report.json"));
}

// Issue 14.5: swapped or identical cameras still give plausible clouds and angles; the order
// is judged from the calibration's baseline and the disparities of matched features, and the
// run is refused before it writes anything.
TEST(Process, SwappedOrIdenticalCamerasAreRefused) {
  const Shot shot = open_shot(short_shot().dir);
  const StereoRectification rectification = make_rectification(shot.calibration);
  const StereoPair pair = read_stereo_pair(shot, 0);
  const StereoOrderCheck in_order = check_stereo_order(rectification, pair.left, pair.right);
  const StereoOrderCheck swapped = check_stereo_order(rectification, pair.right, pair.left);
  std::cout << "in order: " << in_order.matches << " matches, median disparity " << in_order.median_disparity_px
            << " px; swapped: " << swapped.matches << ", " << swapped.median_disparity_px << " px\n";
  EXPECT_TRUE(in_order.decided);
  EXPECT_TRUE(in_order.problem.empty()) << in_order.problem;
  EXPECT_GT(in_order.median_disparity_px, 10.0);
  EXPECT_TRUE(swapped.decided);
  EXPECT_NE(swapped.problem.find("swapped"), std::string::npos) << swapped.problem;
  EXPECT_NE(check_stereo_order(rectification, pair.left, pair.left).problem.find("identical"), std::string::npos);
  EXPECT_NE(compute_stereo_cloud(rectification, shot.calibration, pair.left, pair.left).failure.find("identical"),
            std::string::npos);

  const auto with_cameras = [&](const std::string& name, const nlohmann::json& cameras) {
    const fs::path dir = scratch() / name;
    fs::copy(short_shot().dir, dir, fs::copy_options::recursive);
    nlohmann::json info = read_json(dir / "shot.json");
    info["cameras"] = cameras;
    std::ofstream(dir / "shot.json", std::ios::trunc) << info.dump(2);
    return dir;
  };
  for (const auto& [name, cameras, expected] :
       {std::tuple{"swapped_cameras", nlohmann::json{"cam1", "cam0"}, "swapped"},
        std::tuple{"one_camera_twice", nlohmann::json{"cam0", "cam0"}, "identical"}}) {
    const fs::path out = scratch() / (std::string(name) + "_out");
    try {
      process_shot(with_cameras(name, cameras), short_shot().stick, out, {});
      ADD_FAILURE() << name << ": expected an error";
    } catch (const FileError& e) {
      EXPECT_NE(std::string(e.what()).find(expected), std::string::npos) << e.what();
    }
    EXPECT_FALSE(fs::exists(out / "report.json")) << name;
  }
}

// Issue 14.12: one blank frame fails alone with the reason, and is no neighbour for the motion
// mask of the next (against a blank image every pixel moves: the whole view would go to ICP and
// the frame take seconds, or fail).
TEST(Process, ABlankFrameFailsAloneAndIsNoNeighbour) {
  const fs::path shot = scratch() / "blank_frame";
  fs::copy(short_shot().dir, shot, fs::copy_options::recursive);
  const cv::Mat blank(608, 672, CV_8UC1, cv::Scalar(0));
  for (const char* camera : {"cam0", "cam1"}) cv::imwrite((shot / camera / "000004.png").string(), blank);
  const fs::path out = scratch() / "blank_frame_out";
  const ProcessSummary s = process_shot(shot, short_shot().stick, out, {});
  EXPECT_EQ(s.failed_frames, 1);
  const auto frames = read_json(out / "report.json").at("frames");
  for (const auto& f : frames) {
    if (f.at("frame").get<int>() == 4)
      EXPECT_NE(f.at("failure").get<std::string>().find("both images are blank"), std::string::npos) << f.at("failure");
    else
      EXPECT_TRUE(f.at("ok").get<bool>()) << "frame " << f.at("frame") << ": " << f.at("failure");
  }
  // Against a blank image most of the view "moves": the mask refuses it rather than hand the
  // whole view on.
  const cv::Mat frame = read_stereo_pair(open_shot(shot), 3).left;
  const MotionMaskResult m = CpuMotionMask().run(blank, frame);
  EXPECT_FALSE(m.ok);
  EXPECT_NE(m.failure.find("of the image changed"), std::string::npos) << m.failure;
}

}  // namespace
}  // namespace sb

namespace sb {
namespace {

// A 3-frame shot too small to reconstruct (every frame fails fast): enough for the rules about
// the result directory, which do not depend on frames succeeding.
const TestShot& tiny_shot() {
  static const TestShot shot = [] {
    static const auto stale = fs::remove_all(scratch());
    (void)stale;
    TestShot s;
    s.dir = scratch() / "tiny_shot";
    synth::SynthOptions o;
    o.frames = 3;
    o.samples_per_pixel = 1;
    o.rig.width = 96;
    o.rig.height = 80;
    o.rig.focal_px = 150;
    synth::synthesize_shot(o, s.dir);
    s.stick = load_template(s.dir / "truth" / "template");
    return s;
  }();
  return shot;
}

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const std::exception& e) {
    return e.what();
  }
  return "";
}

// A live shot is processed from memory while it is still being written: its identity in
// report.json comes from what is in memory (it read shot.json from disk, which was not there
// yet), and is the one the shot has once written.
TEST(Process, AShotNotYetOnDiskIsProcessedAndKeepsItsIdentity) {
  const TestShot& shot = tiny_shot();
  Shot in_memory = open_shot(shot.dir);
  const std::string id = shot_identity(in_memory);
  in_memory.dir = scratch() / "not_written_yet";
  const fs::path out = scratch() / "in_memory_out";
  process_shot(in_memory, [&](int k) { return read_stereo_pair(open_shot(shot.dir), k); }, shot.stick, out, {});
  const nlohmann::json report = nlohmann::json::parse(std::ifstream(out / "report.json"));
  EXPECT_EQ(report.at("shot_id"), id);
}

// Issue 14.3: --resume continues exactly the run it finds, or refuses with the reason.
TEST(Process, ResumeRefusesAnotherRangeShotTemplateOrSetting) {
  const TestShot& shot = tiny_shot();
  const fs::path out = scratch() / "tiny_out";
  ProcessOptions run;
  run.first_frame = 1;
  run.end_frame = 3;
  process_shot(shot.dir, shot.stick, out, run);
  const std::string report = [&] {
    std::ifstream in(out / "report.json");
    return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  }();
  ProcessOptions resume = run;
  resume.resume = true;
  ProcessOptions other_range = resume;
  other_range.first_frame = 0;
  EXPECT_NE(error_of([&] { process_shot(shot.dir, shot.stick, out, other_range); }).find("frames 1:3"), std::string::npos);
  other_range.first_frame = 1;
  other_range.end_frame = 2;
  EXPECT_NE(error_of([&] { process_shot(shot.dir, shot.stick, out, other_range); }).find("--frames"), std::string::npos);

  const fs::path copy = scratch() / "tiny_copy";
  fs::copy(shot.dir, copy, fs::copy_options::recursive);
  EXPECT_NE(error_of([&] { process_shot(copy, shot.stick, out, resume); }).find("the shot"), std::string::npos);

  StickTemplate moved = shot.stick;
  moved.surface.vertices[0].x() += 0.001;
  moved.volume.vertices[0].x() += 0.001;
  EXPECT_NE(error_of([&] { process_shot(shot.dir, moved, out, resume); }).find("another template"), std::string::npos);

  // Another RANSAC draw, stereo matcher, weight or final step would mix two runs' frames (a
  // resume with another --stereo and --line-weight went through and named the new matcher for all).
  ProcessOptions other_seed = resume;
  other_seed.pipeline.curve.seed = 5;
  EXPECT_NE(error_of([&] { process_shot(shot.dir, shot.stick, out, other_seed); }).find("curve_seed 1, this one with 5"),
            std::string::npos);
  ProcessOptions other_stereo = resume;
  other_stereo.pipeline.stereo_method = StereoMethod::sgm;
  EXPECT_NE(error_of([&] { process_shot(shot.dir, shot.stick, out, other_stereo); }).find("stereo \"opencv-sgbm\""),
            std::string::npos);
  ProcessOptions other_weight = resume;
  other_weight.pipeline.weights.line = 5;
  EXPECT_NE(error_of([&] { process_shot(shot.dir, shot.stick, out, other_weight); }).find("line_weight_n_per_m"),
            std::string::npos);
  ProcessOptions no_final = resume;
  no_final.pipeline.final_alignment = false;
  EXPECT_NE(error_of([&] { process_shot(shot.dir, shot.stick, out, no_final); }).find("final_alignment true"),
            std::string::npos);

  std::ifstream in(out / "report.json");
  EXPECT_EQ(std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>()), report)
      << "a refused resume leaves the result as it was";
  EXPECT_EQ(error_of([&] { process_shot(shot.dir, shot.stick, out, resume); }), "") << "the same run resumes";
}

// Issue 14.4: --out must be a directory of its own.
TEST(Process, OutputMustBeADirectoryOfItsOwn) {
  const TestShot& shot = tiny_shot();
  EXPECT_NE(error_of([&] { process_shot(shot.dir, shot.stick, "", {}); }).find("empty path"), std::string::npos);
  EXPECT_NE(error_of([&] { process_shot(shot.dir, shot.stick, " ", {}); }).find("empty path"), std::string::npos);
  EXPECT_NE(error_of([&] { process_shot(shot.dir, shot.stick, shot.dir, {}); }).find("inside it"), std::string::npos);
  EXPECT_NE(error_of([&] { process_shot(shot.dir, shot.stick, shot.dir / "result", {}); }).find("inside it"),
            std::string::npos);
  EXPECT_FALSE(fs::exists(shot.dir / "result"));
  EXPECT_FALSE(fs::exists(shot.dir / "report.json"));
  const fs::path foreign = scratch() / "foreign";
  fs::create_directories(foreign / "meshes");
  std::ofstream(foreign / "notes.txt") << "mine";
  EXPECT_NE(error_of([&] { process_shot(shot.dir, shot.stick, foreign, {}); }).find("notes.txt"), std::string::npos);
  EXPECT_FALSE(fs::exists(foreign / "report.json"));
}

}  // namespace
}  // namespace sb

namespace sb {
namespace {

// Issue 14.11: a second writer of one result directory is refused while the first holds it.
TEST(Process, SecondWriterOfOneOutputIsRefused) {
  const TestShot& shot = tiny_shot();
  const fs::path out = scratch() / "locked_out";
  {
    const DirectoryLock first(out);  // as another run would hold it
    const std::string e = error_of([&] { process_shot(shot.dir, shot.stick, out, {}); });
    EXPECT_NE(e.find("another stickbend run"), std::string::npos) << e;
    EXPECT_FALSE(fs::exists(out / "report.json"));
  }
  EXPECT_EQ(error_of([&] { process_shot(shot.dir, shot.stick, out, {}); }), "") << "free once the first is done";
  EXPECT_TRUE(fs::exists(out / "report.json"));
}

}  // namespace
}  // namespace sb
