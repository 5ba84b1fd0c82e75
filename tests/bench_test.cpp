// `stickbend bench` and `stickbend compare` on a tiny synthetic shot: the JSON carries the
// documented fields (benchmarks/README.md) with measured values, and compare's exit status
// agrees with its own table. And `stickbend demo --backend both`, the other GPU-against-CPU view.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "cli_test_support.h"
#include "pipeline/parity.h"

#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

using sb::testing::CommandRun;
CommandRun run(const std::string& args) { return sb::testing::run_stickbend(args); }

fs::path scratch() { return fs::path(STICKBEND_TEST_TMP) / ("bench_" + std::to_string(::getpid())); }

class Cleanup : public ::testing::Environment {
 public:
  void TearDown() override { fs::remove_all(scratch()); }
};
const auto* cleanup = ::testing::AddGlobalTestEnvironment(new Cleanup);

// The first six frames of a slap shot's rise (its bend peaks at frame 16, so the stick starts
// straight and every frame is aligned) at the capture size, 1 sample per pixel, made once.
const fs::path& shot() {
  static const fs::path dir = [] {
    fs::remove_all(scratch());
    fs::create_directories(scratch());
    const fs::path d = scratch() / "shot";
    const CommandRun synth = run("synth --frames 6 --peak-frame 16 --samples 1 --out " + d.string());
    EXPECT_EQ(synth.exit_code, 0) << synth.output;
    return d;
  }();
  return dir;
}

json read_json(const fs::path& path) {
  std::ifstream in(path);
  json j;
  in >> j;
  return j;
}

}  // namespace

TEST(Bench, WritesTheDocumentedJsonWithMeasuredTimes) {
  const fs::path out = scratch() / "bench.json";
  const CommandRun bench =
      run("bench " + shot().string() + " --frames 5 --warmup 0 --repeats 1 --gpu-fem-iterations 50 --json " + out.string());
  ASSERT_EQ(bench.exit_code, 0) << bench.output;
  EXPECT_NE(bench.output.find("baseline: reference system (i7-6700)"), std::string::npos) << bench.output;
  const json j = read_json(out);
  EXPECT_EQ(j.at("format"), "stickbend-bench");
  EXPECT_EQ(j.at("reference").at("frame_ms").get<double>(), 100000);
  EXPECT_EQ(j.at("reference").at("bend_step_ms").get<double>(), 87000);
  EXPECT_GT(j.at("peak_memory_mib").get<double>(), 10);
  EXPECT_FALSE(j.at("device").get<std::string>().empty());
  ASSERT_EQ(j.at("backends").size(), 2u);
  for (const json& b : j.at("backends")) {
    SCOPED_TRACE(b.at("backend").get<std::string>());
    EXPECT_EQ(b.at("measured_frames").get<int>(), 5);
    EXPECT_EQ(b.at("failed_frames").get<int>(), 0) << b.at("failures").dump();
    for (const char* stage : {"stereo", "motion_mask", "icp", "prune", "curve", "fem", "total"}) {
      ASSERT_TRUE(b.at("stages").contains(stage)) << stage;
      const json& s = b.at("stages").at(stage);
      EXPECT_GT(s.at("median_ms").get<double>(), 0) << stage;
      EXPECT_GE(s.at("p90_ms").get<double>(), s.at("median_ms").get<double>()) << stage;
    }
    // The stages' sum cannot exceed the frame's total.
    EXPECT_LT(b["stages"]["stereo"]["median_ms"].get<double>(), b["stages"]["total"]["median_ms"].get<double>());
  }
  const json& gpu = j["backends"][1];
  EXPECT_EQ(gpu.at("backend"), "gpu");
  // The second pruning runs on the device on every frame (the motion mask only beside the GPU SGM).
  EXPECT_GT(gpu["stages"]["prune"].at("gpu").at("median_ms").get<double>(), 0) << "GPU timestamps";

  const json& icp = j.at("peers").at("icp");
  for (const char* k : {"ours_cpu", "ours_gpu", "open3d"}) {
    SCOPED_TRACE(k);
    EXPECT_GT(icp.at(k).at("ms").get<double>(), 0);
    EXPECT_GT(icp.at(k).at("fitness").get<double>(), 0.5);
    EXPECT_TRUE(std::isfinite(icp.at(k).at("rmse_mm").get<double>()));
  }
  EXPECT_GT(j["peers"].at("flow").at("opencv_dis_fast_ms").get<double>(), 0);
  // Stereo: SGBM whole and restricted, SGM's reference and GPU stage on the region, same frame.
  for (const char* key : {"sgbm_full", "sgbm_region", "sgm_cpu_region", "sgm_gpu_region", "sgm_gpu_full"}) {
    const json& stereo = j["peers"].at("stereo").at(key);
    EXPECT_GT(stereo.at("ms").get<double>(), 0) << key;
    EXPECT_TRUE(stereo.at("ok").get<bool>()) << key;
    EXPECT_GT(stereo.at("points").get<std::size_t>(), 1000u) << key;
  }
  EXPECT_GT(j["peers"].at("fem").at("cpu_ldlt").at("ms").get<double>(), 0);
  EXPECT_LE(j["peers"]["fem"].at("gpu").at("linear_iterations").get<int>(), 50) << "capped";
}

TEST(Compare, ExitStatusAgreesWithItsTable) {
  const fs::path out = scratch() / "compare.json";
  const CommandRun compare = run("compare " + shot().string() + " --frames 6 --json " + out.string());
  std::cout << compare.output;
  // compare exits 2 where any row is out of tolerance or has no data. On this shot every stage
  // is within its tolerance, as on the demo shot's 60 frames (benchmarks/README.md), so the table
  // must read ok throughout and the exit status be 0.
  EXPECT_EQ(compare.exit_code, 0) << compare.output;
  const json j = read_json(out);
  EXPECT_TRUE(j.at("ok").get<bool>());
  EXPECT_TRUE(j.at("failures").empty()) << "no backend lost a frame: " << j["failures"].dump();
  std::set<std::string> names;
  // Each row checks against the parity table the tests use (pipeline/parity.h).
  const std::map<std::string, sb::parity::Tolerance> table = {
      {"stereo_disparity", sb::parity::kStereoDisparity}, {"stereo_points", sb::parity::kStereoPoints},
      {"motion_mask", sb::parity::kMotionMask}, {"prune_distance", sb::parity::kClosestPoint},
      {"medial_axis", sb::parity::kMedialAxis}, {"icp_translation", sb::parity::kIcpTranslation}, {"icp_rotation", sb::parity::kIcpRotation},
      {"bend_search_score", sb::parity::kBendSearchScore}, {"bend_search_shape", sb::parity::kBendSearchShape},
      {"shaft_offsets", sb::parity::kShaftOffsets}, {"curve_inliers", sb::parity::kCurveInliers}, {"fem_positions", sb::parity::kFemPositions},
      {"bend_angles", sb::parity::kBendAngles}, {"shape", sb::parity::kShape}};
  for (const json& row : j.at("stages")) {
    const std::string name = row.at("stage").get<std::string>();
    names.insert(name);
    ASSERT_TRUE(table.count(name)) << name;
    EXPECT_EQ(row.at("tolerance").get<double>(), table.at(name).absolute) << name;
    EXPECT_EQ(row.at("relative_tolerance").get<double>(), table.at(name).relative) << name;
    // max is null where one backend lost a frame the other kept.
    const bool ok = row.at("count").get<std::size_t>() > 0 && row.at("max").is_number() &&
                    row["max"].get<double>() <= row.at("tolerance").get<double>();
    EXPECT_EQ(row.at("ok").get<bool>(), ok) << name;
    EXPECT_TRUE(ok) << name << ": " << row.dump();
    EXPECT_EQ(row.at("within").get<std::size_t>(), row["count"].get<std::size_t>())
        << name << ": every difference is within a tolerance its maximum is";
  }
  EXPECT_EQ(names, (std::set<std::string>{"stereo_disparity", "stereo_points", "motion_mask", "prune_distance",
                                          "medial_axis", "icp_translation", "icp_rotation", "bend_search_score", "bend_search_shape",
                                          "shaft_offsets", "curve_inliers", "fem_positions",
                                          "bend_angles", "shape"}));
}

TEST(Bench, BadInputIsReportedNotCrashed) {
  const CommandRun missing = run("bench " + (scratch() / "no-such-shot").string());
  EXPECT_NE(missing.exit_code, 0);
  const CommandRun too_many = run("compare " + shot().string() + " --frames 40");
  EXPECT_EQ(too_many.exit_code, 1) << too_many.output;
  EXPECT_NE(too_many.output.find("fewer than the 40"), std::string::npos) << too_many.output;
}

TEST(Demo, BothBackendsAreEvaluatedAndCompared) {
  const fs::path out = scratch() / "demo";
  // Seed 7 as pipeline_process_test's shot (there at 1 sample a pixel). The first 10 frames of the
  // rise (the bend peaks at frame 16): a shot must start straight for its first frame to be
  // aligned. The whole 36-frame shot on both backends: benchmarks/full-size-checks.sh.
  const CommandRun demo =
      run("demo --frames 10 --peak-frame 16 --seed 7 --backend both --out " + out.string());  // 2026 stays unseen
  ASSERT_EQ(demo.exit_code, 0) << demo.output;
  for (const char* line : {"slapshot, 10 frames, cpu backend", "slapshot, 10 frames, gpu backend", "gpu backend against cpu",
                           "angles within 0.1 deg"})
    EXPECT_NE(demo.output.find(line), std::string::npos) << line << " missing from:\n" << demo.output;
  EXPECT_TRUE(fs::exists(out / "result" / "eval.json"));
  EXPECT_TRUE(fs::exists(out / "result_gpu" / "eval.json"));
  const json a = read_json(out / "backends.json");
  const auto compared = a.at("angles_compared").get<std::size_t>();
  EXPECT_EQ(compared, 20u) << "no frame failed: " << a.dump() << "\n" << demo.output;
  // Issue 7: the same angles within 0.1 degree, every frame and the shot's maxima.
  EXPECT_EQ(a.at("angles_within").get<std::size_t>(), compared) << a.dump();
  EXPECT_LE(a.at("worst_difference_deg").get<double>(), 0.1) << a.dump();
  EXPECT_LE(a.at("max_angle_ab_difference_deg").get<double>(), 0.1);
  EXPECT_LE(a.at("max_angle_ac_difference_deg").get<double>(), 0.1);
  EXPECT_GE(a.at("worst_difference_deg").get<double>(), a.at("median_difference_deg").get<double>());
}
