#include "analysis/evaluate.h"

#include "analysis/bend_plot.h"
#include "analysis/shot_summary.h"
#include "capture/shot.h"
#include "geometry/files.h"
#include "geometry/mesh_io.h"
#include "stick_template/stick_template.h"
#include "synth/synthesize.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include <cstdio>
#include <fstream>
#include <optional>
#include <unistd.h>

namespace fs = std::filesystem;

namespace {

// One tiny shot per test process (ctest runs each test in its own process); `peak_frame` as
// synth's (unset: the preset's, so that the 4 frames bend).
fs::path tiny_shot(const std::string& name = "eval_shot_", std::optional<int> peak_frame = std::nullopt) {
  const fs::path dir = fs::path(STICKBEND_TEST_TMP) / (name + std::to_string(::getpid()));
  if (!fs::exists(dir)) {
    sb::synth::SynthOptions o;
    o.frames = 4;
    o.peak_frame = peak_frame;
    o.samples_per_pixel = 1;
    o.rig.width = 96;
    o.rig.height = 80;
    o.rig.focal_px = 140;
    sb::synth::synthesize_shot(o, dir);
  }
  return dir;
}

// An output directory whose meshes are the truth meshes passed through `change`.
fs::path output_from_truth(const fs::path& shot, const std::string& name,
                           const std::function<void(int, sb::TriangleMesh&)>& change) {
  const fs::path out = shot.parent_path() / (shot.filename().string() + "_" + name);
  fs::remove_all(out);
  fs::create_directories(out / "meshes");
  for (int f = 0; f < 4; ++f) {
    sb::TriangleMesh m = sb::read_triangle_mesh(shot / "truth" / "meshes" / sb::frame_file_name(f, ".ply"));
    change(f, m);
    if (!m.vertices.empty()) sb::write_triangle_mesh(out / "meshes" / sb::frame_file_name(f, ".ply"), m);
  }
  return out;
}

}  // namespace

TEST(Evaluate, TruthAgainstItselfHasNoError) {
  const fs::path shot = tiny_shot();
  const sb::ShotEvaluation e = sb::evaluate_reconstruction(output_from_truth(shot, "same", [](int, sb::TriangleMesh&) {}), shot);
  EXPECT_EQ(e.failed_frames, 0);
  EXPECT_EQ(e.max_vertex_error_mm, 0.0);
  EXPECT_NEAR(e.max_angle_ac_error_deg, 0.0, 1e-6);  // truth angles are stored with 10 digits
  EXPECT_NEAR(e.max_angle_ab_error_deg, 0.0, 1e-6);
  EXPECT_GT(e.truth_max_angle_ac_deg, 5.0);
}

TEST(Evaluate, KnownPerturbationGivesKnownError) {
  const fs::path shot = tiny_shot();
  const sb::StickTemplate stick = sb::load_template(shot / "truth" / "template");
  // Shaft vertices moved 2 mm sideways, blade 3 mm; a rigid shift leaves the angles alone.
  const fs::path out = output_from_truth(shot, "shifted", [&](int, sb::TriangleMesh& m) {
    for (std::int32_t v : stick.labels.shaft_vertices) m.vertices[static_cast<std::size_t>(v)].x() += 0.002;
    for (std::int32_t v : stick.labels.blade_vertices) m.vertices[static_cast<std::size_t>(v)].y() += 0.003;
  });
  const sb::ShotEvaluation e = sb::evaluate_reconstruction(out, shot);
  EXPECT_NEAR(e.mean_shaft_rms_mm, 2.0, 1e-6);
  EXPECT_NEAR(e.mean_blade_rms_mm, 3.0, 1e-6);
  EXPECT_NEAR(e.max_vertex_error_mm, 3.0, 1e-6);
  EXPECT_NEAR(e.max_angle_ac_error_deg, 0.0, 1e-6);
}

TEST(Evaluate, AngleErrorAndFailedFrames) {
  const fs::path shot = tiny_shot();
  const sb::StickTemplate stick = sb::load_template(shot / "truth" / "template");
  // Frame 1 missing; frames rotated about marker A's origin by 1 degree below it shift the A-C
  // angle by up to 1 degree: rotate every vertex beyond marker B's origin.
  const fs::path out = output_from_truth(shot, "bent", [&](int f, sb::TriangleMesh& m) {
    if (f == 1) {
      m.vertices.clear();
      return;
    }
    const auto& c = stick.labels.markers[2];
    const sb::Vec3 origin = m.vertices[static_cast<std::size_t>(c.vertices[0])];
    const Eigen::Matrix3d r = Eigen::AngleAxisd(M_PI / 180, sb::Vec3::UnitZ()).toRotationMatrix();
    for (std::int32_t v : c.vertices) {
      auto& p = m.vertices[static_cast<std::size_t>(v)];
      p = origin + r * (p - origin);
    }
  });
  const sb::ShotEvaluation e = sb::evaluate_reconstruction(out, shot);
  EXPECT_EQ(e.failed_frames, 1);
  EXPECT_TRUE(e.frames[1].failed);
  EXPECT_NE(e.frames[1].failure.find("no mesh"), std::string::npos);
  // Marker C's frame turned by 1 degree about camera z: its shaft direction turns by at most 1.
  for (int f : {0, 2, 3}) {
    EXPECT_LE(std::abs(e.frames[static_cast<std::size_t>(f)].angle_ac_error_deg), 1.0 + 1e-9);
    EXPECT_GT(std::abs(e.frames[static_cast<std::size_t>(f)].angle_ac_error_deg), 0.2);
    EXPECT_NEAR(e.frames[static_cast<std::size_t>(f)].angle_ab_error_deg, 0.0, 1e-6);
  }
}

// What report.json says of the run: eval measures only the frames it covered, of an interrupted
// run those it reached, and refuses a result made from another shot (it measured a slap shot's
// result against a wrist shot's truth, and counted the frames a range left out as failed).
TEST(Evaluate, OnlyTheRunsFramesOfItsOwnShot) {
  const fs::path shot = tiny_shot();
  const fs::path out = output_from_truth(shot, "report", [](int, sb::TriangleMesh&) {});
  const std::string id = sb::shot_identity(sb::open_shot(shot));
  const auto report = [&](const nlohmann::json& extra) {
    nlohmann::json r = {{"format", "stickbend-result"},
                        {"shot", shot.string()},
                        {"frames", {{{"frame", 1}, {"quality", "ok"}}, {{"frame", 2}, {"quality", "doubtful"}}}}};
    r.update(extra);
    std::ofstream(out / "report.json") << r.dump();
  };
  report({{"shot_id", id}, {"frame_range", {1, 4}}, {"complete", true}});
  sb::ShotEvaluation e = sb::evaluate_reconstruction(out, shot);
  ASSERT_EQ(e.frames.size(), 3u);
  EXPECT_EQ(e.frames[0].frame, 1);
  EXPECT_EQ(e.failed_frames, 0);
  EXPECT_EQ(e.doubtful_frames, 1);
  EXPECT_TRUE(e.complete);

  report({{"shot_id", id}, {"frame_range", {0, 4}}, {"complete", false}});  // stopped after frame 2
  e = sb::evaluate_reconstruction(out, shot);
  EXPECT_FALSE(e.complete);
  EXPECT_EQ(e.first_frame, 0);
  EXPECT_EQ(e.end_frame, 3);
  EXPECT_EQ(e.frames.size(), 3u);

  report({{"shot_id", "0123456789abcdef"}, {"frame_range", {0, 4}}, {"complete", true}});
  EXPECT_THROW(sb::evaluate_reconstruction(out, shot), sb::FileError);
  report({{"shot_id", id}, {"frame_range", {0, 9}}, {"complete", true}});
  EXPECT_THROW(sb::evaluate_reconstruction(out, shot), sb::FileError);

  // The labels may be edited after processing; the shot stays the same shot.
  const fs::path relabelled = shot.parent_path() / (shot.filename().string() + "_relabelled");
  fs::remove_all(relabelled);
  fs::copy(shot, relabelled, fs::copy_options::recursive);
  nlohmann::json info = nlohmann::json::parse(std::ifstream(relabelled / "shot.json"));
  info["labels"] = {{"player", "someone"}};
  std::ofstream(relabelled / "shot.json") << info.dump(2);
  EXPECT_EQ(sb::shot_identity(sb::open_shot(relabelled)), id);
  info["fps"] = 500.0;
  std::ofstream(relabelled / "shot.json") << info.dump(2);
  EXPECT_NE(sb::shot_identity(sb::open_shot(relabelled)), id);
}

// The gpu backend's evaluation against the cpu's: plain data, no shot.
TEST(CompareBackends, CountsPerFrameAnglesWithinTheToleranceAndSkipsFailures) {
  const auto frame = [](int k, double ab, double ac, bool failed = false) {
    sb::FrameEvaluation f;
    f.frame = k;
    f.angle_ab_deg = ab;
    f.angle_ac_deg = ac;
    f.failed = failed;
    return f;
  };
  sb::ShotEvaluation cpu, gpu;
  cpu.frames = {frame(0, 1.0, 2.0), frame(1, 5.0, 8.0), frame(2, 9.0, 15.0), frame(3, 4.0, 6.0, true), frame(4, 2.0, 3.0, true)};
  gpu.frames = {frame(0, 1.05, 2.0), frame(1, 5.0, 8.5), frame(2, 9.09, 14.99), frame(3, 4.0, 6.0), frame(4, 0, 0, true)};
  cpu.max_angle_ab_deg = 9.0, cpu.max_angle_ac_deg = 15.0;
  gpu.max_angle_ab_deg = 9.09, gpu.max_angle_ac_deg = 14.99;
  const sb::BackendAgreement a = sb::compare_backends(cpu, gpu);
  EXPECT_EQ(a.angles, 6u) << "frames 0 to 2; frame 3 failed on one side, frame 4 on both";
  EXPECT_EQ(a.within, 5u) << "all but frame 1's A-C (0.5 deg)";
  EXPECT_EQ(a.unmatched_frames, 1);
  EXPECT_NEAR(a.worst_deg, 0.5, 1e-12);
  EXPECT_EQ(a.worst_frame, 1);
  EXPECT_NEAR(a.median_deg, 0.03, 1e-12) << "the mean of the middle two, 0.01 and 0.05, of 0.05, 0, 0, 0.5, 0.09, 0.01";
  EXPECT_NEAR(a.max_angle_ab_deg, 0.09, 1e-12);
  EXPECT_NEAR(a.max_angle_ac_deg, 0.01, 1e-12);
}

namespace {

// bend.png shades a doubtful frame, and only then (the shade's amber, BGR 170 220 250).
int amber_pixels(const std::vector<sb::BendSample>& samples) {
  const fs::path png = fs::temp_directory_path() / ("bend_plot_" + std::to_string(::getpid()) + ".png");
  sb::write_bend_plot(png, samples);
  const cv::Mat image = cv::imread(png.string(), cv::IMREAD_COLOR);
  fs::remove(png);
  int n = 0;
  for (int y = 0; y < image.rows; ++y)
    for (int x = 0; x < image.cols; ++x) n += image.at<cv::Vec3b>(y, x) == cv::Vec3b(170, 220, 250);
  return n;
}

TEST(BendPlot, DoubtfulFramesAreShaded) {
  std::vector<sb::BendSample> samples;
  for (int k = 0; k < 20; ++k) samples.push_back({k, k / 275.0, 0.5 * k, 0.8 * k, false});
  EXPECT_EQ(amber_pixels(samples), 0);
  samples[12].doubtful = true;
  EXPECT_GT(amber_pixels(samples), 1000) << "a band the height of the plot";
}

}  // namespace

namespace {

// A damaged report.json is a failed row whose reason a user can read: no nlohmann tag, no
// parser state, and where the file ends early, a word that it was cut short.
TEST(ShotSummary, ADamagedReportIsAFailedRowInPlainWords) {
  const fs::path dir = fs::path(STICKBEND_TEST_TMP) / ("summary_damaged_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const auto problem_of = [&](const std::string& report) {
    std::ofstream(dir / "report.json") << report;
    const sb::ShotSummary s = sb::summarize_result(dir);
    EXPECT_EQ(s.status, sb::ResultStatus::failed);
    EXPECT_EQ(s.problem.find("json.exception"), std::string::npos) << s.problem;
    return s.problem;
  };
  const std::string truncated = problem_of("{\"format\": \"stickbend-result\", \"frames\": [");
  EXPECT_NE(truncated.find("not valid JSON at line 1, column 43"), std::string::npos) << truncated;
  EXPECT_NE(truncated.find("truncated?"), std::string::npos) << truncated;
  const std::string mistyped = problem_of("{\"format\": \"stickbend-result\", \"frames\": 5}");
  EXPECT_NE(mistyped.find("not a stickbend report"), std::string::npos) << mistyped;
  fs::remove_all(dir);
}

// A shot whose first frames failed (recorded from its peak) has maxima only of the rest: the
// row says which failed frames may hold the peak, in both files.
TEST(ShotSummary, FailedFramesThatMayHoldThePeakAreCounted) {
  const fs::path dir = fs::path(STICKBEND_TEST_TMP) / ("summary_peak_lost_" + std::to_string(::getpid()));
  fs::create_directories(dir / "result");
  nlohmann::json frames = nlohmann::json::array();
  frames.push_back({{"frame", 0}, {"ok", false}, {"failure", "global alignment: ICP fitness 0.19"}, {"time_s", 0.0}});
  frames.push_back({{"frame", 1}, {"ok", false}, {"failure", "global alignment: ICP fitness 0.21"}, {"time_s", 0.004}});
  fs::create_directories(dir / "result" / "meshes");
  for (int k = 2; k < 6; ++k) {
    frames.push_back({{"frame", k}, {"ok", true}, {"time_s", k / 275.0}, {"angle_ab_deg", 6.0 - k}, {"angle_ac_deg", 9.0 - k}});
    std::ofstream(dir / "result" / "meshes" / sb::frame_file_name(k, ".ply")) << "ply\n";
  }
  std::ofstream(dir / "result" / "report.json")
      << nlohmann::json{{"format", "stickbend-result"}, {"complete", true}, {"frames", frames}}.dump();
  const sb::ShotSummary s = sb::summarize_result(dir / "result");
  EXPECT_EQ(s.status, sb::ResultStatus::complete) << s.problem;
  EXPECT_EQ(s.peak_may_be_in_failed_frames, (std::vector<int>{0, 1}));
  sb::write_summary_csv(dir / "summary.csv", {s});
  sb::write_summary_json(dir / "summary.json", {s});
  std::ifstream csv(dir / "summary.csv");
  std::string header, row;
  std::getline(csv, header);
  std::getline(csv, row);
  EXPECT_EQ(header.substr(header.rfind(',') + 1), "peak_may_be_in_failed_frames");
  EXPECT_EQ(row.substr(row.rfind(',') + 1), "2") << row;
  const nlohmann::json summary = nlohmann::json::parse(std::ifstream(dir / "summary.json"));
  EXPECT_EQ(summary["shots"][0]["peak_may_be_in_failed_frames"], nlohmann::json::array({0, 1}));
  fs::remove_all(dir);
}

// A complete report whose meshes someone has since deleted is not shown complete: the row says
// which are gone.
TEST(ShotSummary, AResultWithDeletedMeshesIsNotComplete) {
  const fs::path dir = fs::path(STICKBEND_TEST_TMP) / ("summary_thinned_" + std::to_string(::getpid()));
  fs::create_directories(dir / "meshes");
  nlohmann::json frames = nlohmann::json::array();
  for (int k = 0; k < 4; ++k) {
    frames.push_back({{"frame", k}, {"ok", true}, {"time_s", k / 275.0}, {"angle_ab_deg", 1.0 + k}, {"angle_ac_deg", 2.0 + k}});
    if (k != 2) std::ofstream(dir / "meshes" / sb::frame_file_name(k, ".ply")) << "ply\n";
  }
  std::ofstream(dir / "report.json") << nlohmann::json{{"format", "stickbend-result"}, {"complete", true}, {"frames", frames}}.dump();
  const sb::ShotSummary s = sb::summarize_result(dir);
  EXPECT_EQ(s.status, sb::ResultStatus::incomplete);
  EXPECT_NE(s.problem.find("1 of the 4 reconstructed frames' meshes are missing (meshes/000002.ply)"), std::string::npos)
      << s.problem;
  fs::remove_all(dir);
}

}  // namespace

// What a straight stick reads: on a shot whose frames are all straight (its peak far past the
// end), the truth reads 0 on every frame; one frame kinked 2 degrees halfway between marker frames
// B and C makes the mean A-C over the four frames a quarter of that, and leaves A-B alone.
TEST(Evaluate, BentFramesGiveTheMeanSignedErrorWhereTheStickBendsMost) {
  const fs::path shot = tiny_shot("eval_bent_shot_", 12);
  const sb::ShotEvaluation same = sb::evaluate_reconstruction(output_from_truth(shot, "same", [](int, sb::TriangleMesh&) {}), shot);
  // The frames it counts are those with a true A-B of at least half the shot's maximum.
  int expected = 0;
  for (const sb::FrameEvaluation& f : same.frames)
    if (f.truth_angle_ab_deg >= 0.5 * same.truth_max_angle_ab_deg) ++expected;
  ASSERT_GT(same.truth_max_angle_ab_deg, 1.0);
  ASSERT_GT(expected, 0);
  ASSERT_LT(expected, 4);  // the least bent frame is not among them
  EXPECT_EQ(same.bent_frames, expected);
  EXPECT_NEAR(same.bent_mean_angle_ab_error_deg, 0.0, 1e-6);
  // Every frame's shape replaced by the last (the most bent) frame's: on the bent frames the error
  // is its angle less theirs, and the mean says so with its sign (the least bent frame's larger
  // error is left out).
  const sb::TriangleMesh peak = sb::read_triangle_mesh(shot / "truth" / "meshes" / sb::frame_file_name(3, ".ply"));
  const sb::ShotEvaluation all_peak =
      sb::evaluate_reconstruction(output_from_truth(shot, "all_peak", [&](int, sb::TriangleMesh& m) { m = peak; }), shot);
  double ab = 0, ac = 0;
  for (const sb::FrameEvaluation& f : same.frames)
    if (f.truth_angle_ab_deg >= 0.5 * same.truth_max_angle_ab_deg) {
      ab += all_peak.frames[static_cast<std::size_t>(f.frame)].angle_ab_deg - f.truth_angle_ab_deg;
      ac += all_peak.frames[static_cast<std::size_t>(f.frame)].angle_ac_deg - f.truth_angle_ac_deg;
    }
  EXPECT_EQ(all_peak.bent_frames, expected);
  EXPECT_NEAR(all_peak.bent_mean_angle_ab_error_deg, ab / expected, 1e-9);
  EXPECT_NEAR(all_peak.bent_mean_angle_ac_error_deg, ac / expected, 1e-9);
  EXPECT_GT(all_peak.bent_mean_angle_ab_error_deg, 0.5);
  const nlohmann::json j = sb::to_json(all_peak);
  EXPECT_EQ(j.at("bent_frames").get<int>(), expected);
  EXPECT_NEAR(j.at("bent_mean_angle_ab_error_deg").get<double>(), ab / expected, 1e-9);
}

TEST(Evaluate, StraightFramesGiveWhatAStraightStickReads) {
  const fs::path shot = tiny_shot("eval_straight_shot_", 100);
  const sb::StickTemplate stick = sb::load_template(shot / "truth" / "template");
  const sb::TemplateLabels& labels = stick.labels;
  const sb::ShotEvaluation same = sb::evaluate_reconstruction(output_from_truth(shot, "same", [](int, sb::TriangleMesh&) {}), shot);
  EXPECT_EQ(same.straight_frames, 4);
  EXPECT_NEAR(same.straight_mean_angle_ac_deg, 0.0, 1e-6);
  const auto marker_centre = [&](const sb::TriangleMesh& m, std::size_t k) {
    sb::Vec3 c = sb::Vec3::Zero();
    for (const std::int32_t v : labels.markers[k].vertices) c += m.vertices[static_cast<std::size_t>(v)];
    return sb::Vec3(c / static_cast<double>(labels.markers[k].vertices.size()));
  };
  const double s_kink = 0.5 * (labels.markers[1].fraction + labels.markers[2].fraction) * labels.shaft_length;
  const fs::path kinked = output_from_truth(shot, "kinked", [&](int f, sb::TriangleMesh& m) {
    if (f != 1) return;
    // Every vertex past the kink turned 2 degrees about an axis across the shaft there.
    const sb::Vec3 pivot = 0.5 * (marker_centre(m, 1) + marker_centre(m, 2));
    const sb::Vec3 along = (marker_centre(m, 2) - marker_centre(m, 0)).normalized();
    const Eigen::Matrix3d turn = Eigen::AngleAxisd(2 * M_PI / 180, along.unitOrthogonal()).toRotationMatrix();
    for (std::size_t v = 0; v < m.vertices.size(); ++v)
      if ((stick.surface.vertices[v] - labels.butt_end).dot(labels.axis_direction.normalized()) > s_kink)
        m.vertices[v] = pivot + turn * (m.vertices[v] - pivot);
  });
  const sb::ShotEvaluation e = sb::evaluate_reconstruction(kinked, shot);
  EXPECT_EQ(e.straight_frames, 4);
  EXPECT_NEAR(e.straight_mean_angle_ac_deg, 0.5, 1e-3);
  EXPECT_NEAR(e.straight_mean_angle_ab_deg, 0.0, 1e-3);
}
