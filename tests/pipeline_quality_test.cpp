// Per-frame trust (pipeline/frame_quality.h): each check says why it fails, the measurements it
// rests on, and a track started from a wrong first pose (the stick end for end) is flagged or
// rejected on a synthetic frame, where the same frame from the right pose is rated ok.
#include "pipeline/frame_quality.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <iostream>

#include "capture/shot.h"
#include "geometry/mesh_io.h"
#include "pipeline/frame_pipeline.h"
#include "synth/synthesize.h"

namespace sb {
namespace {

namespace fs = std::filesystem;

bool has_reason(const FrameAssessment& a, const std::string& part) {
  for (const std::string& r : a.reasons)
    if (r.find(part) != std::string::npos) return true;
  return false;
}

// Checks of a clean tracked frame, as the six clean shots give them (README, "Frame quality").
FrameChecks clean() {
  FrameChecks c;
  c.curve_coverage = 0.82;
  c.curve_length_ratio = 1.001;
  c.line_residual_mm = 1.2;
  c.last_pass_change_mm = 2;
  c.blade_drop_mm = 1040;
  c.pose_jump_mm = 3;
  c.shaft_thirds_covered = {0.55, 0.5, 0.85};
  c.blade_covered = 0.5;
  return c;
}

TEST(FrameQuality, CleanChecksAreOkAndEachFailingCheckSaysWhy) {
  const FrameQualityOptions o;
  const FrameAssessment ok = assess_frame(clean(), o);
  EXPECT_EQ(ok.quality, FrameQuality::ok);
  EXPECT_TRUE(ok.reasons.empty());
  const auto doubtful_by = [&](auto change, const std::string& reason) {
    FrameChecks c = clean();
    change(c);
    const FrameAssessment a = assess_frame(c, o);
    EXPECT_EQ(a.quality, FrameQuality::doubtful) << reason;
    EXPECT_EQ(a.reasons.size(), 1u) << reason;
    EXPECT_TRUE(has_reason(a, reason)) << (a.reasons.empty() ? std::string("no reason") : a.reasons[0]);
  };
  doubtful_by([&](FrameChecks& c) { c.curve_coverage = o.min_curve_coverage - 0.01; }, "shaft curve fitted over");
  doubtful_by([&](FrameChecks& c) { c.curve_length_ratio = 1 + 2 * o.max_curve_stretch; }, "shaft curve length");
  doubtful_by([&](FrameChecks& c) { c.curve_length_ratio = 1 - 2 * o.max_curve_stretch; }, "shaft curve length");
  doubtful_by([&](FrameChecks& c) { c.line_residual_mm = o.max_line_residual_mm + 0.1; }, "constraint line");
  doubtful_by([&](FrameChecks& c) { c.last_pass_change_mm = o.max_last_pass_change_mm + 0.1; }, "bend still moving");
  doubtful_by([&](FrameChecks& c) { c.blade_drop_mm = -200; }, "upside down");
  doubtful_by([&](FrameChecks& c) { c.pose_jump_mm = o.max_pose_jump_mm + 0.1; }, "pose jumped");
  doubtful_by([&](FrameChecks& c) { c.bend_rate_deg_s = o.max_bend_rate_deg_s + 1; }, "bend turned since");
  doubtful_by([&](FrameChecks& c) { c.shaft_thirds_covered[0] = o.min_shaft_third_covered - 0.01; }, "butt third");
  doubtful_by([&](FrameChecks& c) { c.shaft_thirds_covered[2] = 0; }, "hosel third");
  doubtful_by([&](FrameChecks& c) { c.blade_covered = 0; }, "blade off the cloud");
  doubtful_by([&](FrameChecks& c) { c.covered_start_fitness = 0.23; }, "started on the stick's coverage at ICP fitness 0.23");
  EXPECT_STREQ(to_string(FrameQuality::doubtful), "doubtful");
}

TEST(FrameQuality, CurveLengthOfAStraightAndOfAStretchedCurve) {
  ShaftCurve straight;
  straight.s_min = 0.1;
  straight.s_max = 1.0;
  straight.c[1] = Vec3(1, 0, 0);
  EXPECT_NEAR(curve_length_ratio(straight, 1.3), 1.0, 1e-12);
  ShaftCurve stretched = straight;
  stretched.c[1] = Vec3(0.6, 0.84, 0);  // |c1| = 1.0296: 3% long
  EXPECT_NEAR(curve_length_ratio(stretched, 1.3), std::hypot(0.6, 0.84), 1e-9);
  // A bow of 5 cm on a curve whose axial speed is 1: the bend adds its arc, under 1%.
  ShaftCurve bent = straight;
  bent.c[2] = Vec3(0, 0.05, 0);
  EXPECT_GT(curve_length_ratio(bent, 1.3), 1.0);
  EXPECT_LT(curve_length_ratio(bent, 1.3), 1.01);
}

fs::path scratch() { return fs::path(STICKBEND_TEST_TMP) / ("pipeline_quality_" + std::to_string(::getpid())); }

TEST(FrameQuality, ATrackFromAnUpsideDownFirstPoseIsFlaggedOrRejected) {
  // A 3-frame slap shot: the rise, seed 11, one sample a pixel.
  fs::remove_all(scratch());
  synth::SynthOptions o;
  o.frames = 3;
  o.peak_frame = 16;
  o.seed = 11;
  o.samples_per_pixel = 1;
  synth::synthesize_shot(o, scratch());
  const Shot shot = open_shot(scratch());
  const StickTemplate stick = load_template(scratch() / "truth" / "template");
  const std::vector<Vec3> truth = read_triangle_mesh(scratch() / "truth" / "meshes" / frame_file_name(1, ".ply")).vertices;
  const StereoPair before = read_stereo_pair(shot, 1), frame = read_stereo_pair(shot, 2);
  FramePipeline pipeline(stick, shot.calibration, Backend::cpu, nullptr);

  // The right pose: the truth one frame before.
  Track right;
  right.good(truth, RigidPose{});
  const FrameResult good = pipeline.run(frame.left, frame.right, before.left, right);
  ASSERT_TRUE(good.ok) << good.failure;
  const FrameAssessment rated = assess_frame(good.checks, {});
  EXPECT_EQ(rated.quality, FrameQuality::ok) << (rated.reasons.empty() ? "" : rated.reasons[0]);

  // The same shape turned half a turn about the camera's axis through the shaft's middle: the
  // shaft on its own line, end for end, the blade up where the hands are.
  Vec3 centre = Vec3::Zero();
  for (const std::int32_t v : stick.labels.shaft_vertices) centre += truth[static_cast<std::size_t>(v)];
  centre /= static_cast<double>(stick.labels.shaft_vertices.size());
  RigidPose flip;
  flip.rotation = Eigen::AngleAxisd(M_PI, Vec3::UnitZ()).toRotationMatrix();
  flip.translation = centre - flip.rotation * centre;
  std::vector<Vec3> flipped;
  for (const Vec3& x : truth) flipped.push_back(flip.apply(x));
  EXPECT_GT(blade_drop_mm(stick, truth), 500) << "camera 0 upright: its y points down";
  EXPECT_LT(blade_drop_mm(stick, flipped), -500);
  Track wrong;
  wrong.good(flipped, RigidPose{});
  const FrameResult r = pipeline.run(frame.left, frame.right, before.left, wrong);
  std::cout << "end-for-end start: " << (r.ok ? "not rejected" : "failed: " + r.failure) << "\n";
  EXPECT_FALSE(r.ok) << "ICP's fitness bound rejects it";

  // With ICP's fitness bound off, a later stage rejects it or the checks flag it: never ok.
  PipelineOptions accepting;
  accepting.icp.min_fitness = 0;
  FramePipeline lenient(stick, shot.calibration, Backend::cpu, nullptr, accepting);
  const FrameResult passed = lenient.run(frame.left, frame.right, before.left, wrong);
  const FrameAssessment lenient_rating = assess_frame(passed.checks, {});
  std::cout << "with ICP's bound off: "
            << (passed.ok ? to_string(lenient_rating.quality) : "failed: " + passed.failure) << "\n";
  for (const std::string& reason : lenient_rating.reasons) std::cout << "  " << reason << "\n";
  if (passed.ok) {
    EXPECT_EQ(lenient_rating.quality, FrameQuality::doubtful);
    EXPECT_TRUE(has_reason(lenient_rating, "upside down"));
  }
  fs::remove_all(scratch());
}

}  // namespace
}  // namespace sb
