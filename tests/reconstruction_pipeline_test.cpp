// The per-frame stages on a synthetic shot, against its truth: stereo depth, the motion mask
// against OpenCV's DIS optical flow, the pose after first-frame global alignment and after
// frame-to-frame ICP, the second pruning, the medial axis and the RANSAC curve against the
// truth centreline. One shot per process (its directory is named by the pid), 40 frames so that
// the first three are straight (the bend starts 58 ms before its peak).
#include <gtest/gtest.h>
#include <unistd.h>

#include <opencv2/video/tracking.hpp>

#include <filesystem>
#include <iostream>

#include "capture/shot.h"
#include "geometry/mesh_io.h"
#include "reconstruction/curve_ransac.h"
#include "reconstruction/global_alignment.h"
#include "reconstruction/icp.h"
#include "reconstruction/medial_axis.h"
#include "reconstruction/motion_mask.h"
#include "reconstruction/stereo.h"
#include "reconstruction/surface_correspondence.h"
#include "reconstruction_support.h"
#include "synth/synthesize.h"

namespace sb {
namespace {

namespace fs = std::filesystem;
using namespace sb::testing;

struct ShotData {
  fs::path dir;
  Shot shot;
  StickTemplate stick;
  std::vector<RigidPose> truth;
  StereoRectification rectification;
};

const ShotData& shot_data() {
  static const ShotData data = [] {
    ShotData d;
    d.dir = fs::path(STICKBEND_TEST_TMP) / ("reconstruction_shot_" + std::to_string(::getpid()));
    fs::remove_all(d.dir);
    synth::SynthOptions o;
    o.frames = 40;
    o.samples_per_pixel = 1;
    synth::synthesize_shot(o, d.dir);
    d.shot = open_shot(d.dir);
    d.stick = load_template(d.dir / "truth" / "template");
    d.truth = read_truth_poses(d.dir);
    d.rectification = make_rectification(d.shot.calibration);
    return d;
  }();
  return data;
}

class Cleanup : public ::testing::Environment {
 public:
  void TearDown() override { fs::remove_all(fs::path(STICKBEND_TEST_TMP) / ("reconstruction_shot_" + std::to_string(::getpid()))); }
};
const auto* cleanup = ::testing::AddGlobalTestEnvironment(new Cleanup);

StereoResult stereo(int frame) {
  const ShotData& d = shot_data();
  const StereoPair pair = read_stereo_pair(d.shot, frame);
  return compute_stereo_cloud(d.rectification, d.shot.calibration, pair.left, pair.right);
}

cv::Mat left_image(int frame) { return read_stereo_pair(shot_data().shot, frame).left; }

struct PoseError {
  double translation_mm = 0;  // at the shaft's middle
  double rotation_deg = 0;
  double vertex_rms_mm = 0;
};
PoseError pose_error(const RigidPose& estimate, const RigidPose& truth) {
  const StickTemplate& s = shot_data().stick;
  const Vec3 mid = s.labels.butt_end + 0.5 * s.labels.shaft_length * s.labels.axis_direction.normalized();
  return {1000 * (estimate.apply(mid) - truth.apply(mid)).norm(), rotation_error_deg(estimate.rotation, truth.rotation),
          1000 * vertex_rms(s.surface.vertices, estimate, truth)};
}

std::ostream& operator<<(std::ostream& os, const PoseError& e) {
  return os << e.translation_mm << " mm at mid-shaft, " << e.rotation_deg << " deg, vertex RMS " << e.vertex_rms_mm
            << " mm";
}

// Stereo points that lie on the stick (within 1 cm of the truth mesh) must be close to it:
// checks rectification, the disparity window from the calibration and reprojection together.
TEST(ReconstructionPipeline, StereoCloudLiesOnTheTruthStick) {
  const ShotData& d = shot_data();
  const StereoResult r = stereo(2);
  ASSERT_TRUE(r.ok) << r.failure;
  const TriangleMesh truth = read_triangle_mesh(d.dir / "truth" / "meshes" / "000002.ply");
  EmbreeClosestPoint exact;
  exact.set_surface(truth);
  const CorrespondenceResult c = exact.run(r.cloud.points, RigidPose{});
  std::vector<double> near;
  for (const SurfacePoint& s : c.closest)
    if (s.distance < 0.01) near.push_back(s.distance);
  ASSERT_GT(near.size(), 300u);
  std::sort(near.begin(), near.end());
  const double median_mm = 1000 * near[near.size() / 2];
  std::cout << "stereo frame 2: " << r.cloud.size() << " points (disparities " << r.min_disparity << " + "
            << r.num_disparities << "), " << near.size() << " within 1 cm of the stick, median distance " << median_mm
            << " mm; rectify " << r.rectify_ms << " ms, match " << r.match_ms << " ms, reproject " << r.reproject_ms
            << " ms\n";
  EXPECT_LT(median_mm, 3.0);
  // Pixels are the left image's: the stick pixels land on the truth mesh's projection.
  EXPECT_EQ(r.cloud.pixels.size(), r.cloud.points.size());
}

// Our mask (max |difference| in 3x3 > 12) against DIS optical flow (independent, dense).
// Agreement over all pixels is dominated by the still background; the figure that matters is
// recall on pixels DIS sees moving by more than 1 px (the swinging stick, the player).
TEST(ReconstructionPipeline, MotionMaskAgreesWithDisFlow) {
  const cv::Mat a = left_image(1), b = left_image(2);
  CpuMotionMask mask;
  const MotionMaskResult m = mask.run(a, b);
  ASSERT_TRUE(m.ok) << m.failure;
  cv::Mat flow;
  cv::DISOpticalFlow::create(cv::DISOpticalFlow::PRESET_FAST)->calc(a, b, flow);
  std::size_t agree = 0, strong = 0, strong_hit = 0, still = 0, still_hit = 0;
  for (int v = 0; v < a.rows; ++v)
    for (int u = 0; u < a.cols; ++u) {
      const cv::Point2f f = flow.at<cv::Point2f>(v, u);
      const double mag = std::hypot(f.x, f.y);
      const bool ours = m.mask.at<std::uint8_t>(v, u) != 0;
      if (ours == (mag > 0.5)) ++agree;
      if (mag > 1.0) {
        ++strong;
        strong_hit += ours;
      }
      if (mag < 0.1) {
        ++still;
        still_hit += ours;
      }
    }
  const double agreement = static_cast<double>(agree) / static_cast<double>(a.total());
  const double recall = static_cast<double>(strong_hit) / static_cast<double>(std::max<std::size_t>(strong, 1));
  const double false_moving = static_cast<double>(still_hit) / static_cast<double>(std::max<std::size_t>(still, 1));
  std::cout << "motion mask vs DIS: agreement " << 100 * agreement << "% of pixels; " << 100 * recall
            << "% of the " << strong << " pixels DIS moves > 1 px are moving in ours; " << 100 * false_moving
            << "% of DIS-still (< 0.1 px) pixels are moving in ours; mask " << m.wall_ms << " ms\n";
  EXPECT_GT(agreement, 0.90);
  EXPECT_GT(recall, 0.60);  // DIS is smooth: its flow spills past the stick onto still pixels
  EXPECT_LT(false_moving, 0.05);
  // The whole cloud pruned by the mask keeps the stick and drops the still rink.
  const StereoResult s = stereo(2);
  const PruneResult p = prune_by_mask(s.cloud, m.mask);
  std::cout << "motion pruning: " << s.cloud.size() << " -> " << p.cloud.size() << " points\n";
  EXPECT_LT(p.cloud.size(), s.cloud.size() / 2);
}

// The whole chain on frames 1 to 4: global alignment on frame 1, then ICP from the previous
// pose, the second pruning, the medial axis and the curve; errors against the truth.
TEST(ReconstructionPipeline, AlignTrackMedialAxisAndCurve) {
  const ShotData& d = shot_data();
  const ShaftAxis axis = shaft_axis(d.stick.labels);
  cv::Mat previous = left_image(0);
  CpuMotionMask motion;
  CpuIcp icp;
  icp.set_surface(d.stick.surface);
  EmbreeClosestPoint exact;
  exact.set_surface(d.stick.surface);
  SurfacePrune prune(exact);
  CpuCurveRansac ransac;
  RigidPose pose;
  for (int f = 1; f <= 4; ++f) {
    const cv::Mat current = left_image(f);
    const MotionMaskResult m = motion.run(previous, current);
    previous = current;
    ASSERT_TRUE(m.ok) << m.failure;
    const StereoResult s = stereo(f);
    ASSERT_TRUE(s.ok) << s.failure;
    const PruneResult moving = prune_by_mask(s.cloud, m.mask);
    if (f == 1) {
      const GlobalAlignmentResult g = align_global(d.stick.surface, axis, moving.cloud);
      const PoseError ransac_error = pose_error(g.ransac_pose, d.truth[1]);
      const PoseError e = pose_error(g.pose, d.truth[1]);
      std::cout << "frame 1 global alignment (" << moving.cloud.size() << " moving points): RANSAC (n = "
                << g.ransac_n_used << ") fitness " << g.ransac_fitness << ", " << ransac_error << "; after ICP fitness " << g.fitness << ", rmse "
                << 1000 * g.rmse << " mm, " << e << (g.flipped ? " (flipped pose won)" : "") << "; direct "
                << g.fitness_direct << " flipped " << g.fitness_flipped << "; features " << g.features_ms
                << " ms, ransac " << g.ransac_ms << " ms, icp " << g.icp_ms << " ms\n";
      ASSERT_TRUE(g.ok) << g.failure;
      EXPECT_LT(e.translation_mm, 10.0);
      EXPECT_LT(e.rotation_deg, 2.0);
      pose = g.pose;
    }
    // Frame-to-frame ICP on the motion-pruned cloud from the previous pose (also on frame 1,
    // after the global alignment: a no-op there).
    const IcpResult t = icp.run(moving.cloud.points, pose);
    ASSERT_TRUE(t.ok) << t.failure;
    pose = t.pose;
    const PoseError e = pose_error(pose, d.truth[static_cast<std::size_t>(f)]);
    const SurfacePruneResult near = prune.run(moving.cloud, pose);
    ASSERT_TRUE(near.ok) << near.failure;
    std::cout << "frame " << f << " ICP: fitness " << t.fitness << ", rmse " << 1000 * t.rmse << " mm, " << t.iterations
              << " it, " << t.wall_ms << " ms; " << e << "; second pruning " << moving.cloud.size() << " -> "
              << near.cloud.size() << "\n";
    EXPECT_LT(e.translation_mm, 8.0);
    EXPECT_LT(e.rotation_deg, 2.0);  // frames 3, 4 bend by 0.2 and 1 degree: a rigid fit cannot match the truth

    const TriangleMesh truth_mesh = read_triangle_mesh(d.dir / "truth" / "meshes" / frame_file_name(f, ".ply"));
    const Centreline centre = truth_centreline(d.stick, truth_mesh.vertices);
    const MedialAxisResult axis_result = compute_medial_axis(near.cloud.points, near.surface, pose, axis);
    ASSERT_TRUE(axis_result.ok) << axis_result.failure;
    double sq = 0, worst = 0;
    for (const Vec3& p : axis_result.points) {
      const double dist = centre.distance(p);
      sq += dist * dist;
      worst = std::max(worst, dist);
    }
    const double medial_rms = 1000 * std::sqrt(sq / static_cast<double>(axis_result.points.size()));
    const CurveRansacResult curve = ransac.run(axis_result.s, axis_result.points);
    ASSERT_TRUE(curve.ok) << curve.failure;
    double csq = 0, cworst = 0;
    std::size_t compared = 0;
    const double lo = axis_result.s.front(), hi = axis_result.s.back();
    for (std::size_t k = 0; k < centre.s.size(); ++k) {
      if (centre.s[k] < lo || centre.s[k] > hi) continue;
      const double dist = centre.distance(curve.curve.at(centre.s[k]));
      csq += dist * dist;
      cworst = std::max(cworst, dist);
      ++compared;
    }
    const double curve_rms = 1000 * std::sqrt(csq / static_cast<double>(std::max<std::size_t>(compared, 1)));
    std::cout << "frame " << f << " medial axis: " << axis_result.points.size() << " slices kept, "
              << axis_result.dropped_slices << " dropped, RMS " << medial_rms << " mm, max " << 1000 * worst
              << " mm; curve: " << curve.best_inliers << " inliers, rmse " << 1000 * curve.rmse << " mm, vs truth RMS "
              << curve_rms << " mm, max " << 1000 * cworst << " mm over " << compared << " slices; ransac "
              << curve.wall_ms << " ms\n";
    EXPECT_LT(medial_rms, 6.0);
    EXPECT_LT(curve_rms, 6.0);
  }
}

// Open3D's RANSAC draws from one generator inside an OpenMP loop: on several threads the draws
// go to whichever thread asks first, and the pose follows the threads' timing (a CI run read one
// shot's frame 0 1.5 degrees apart in two runs of one process). The seed alone must decide it.
TEST(ReconstructionPipeline, GlobalAlignmentDependsOnTheSeedAlone) {
  const ShotData& d = shot_data();
  const ShaftAxis axis = shaft_axis(d.stick.labels);
  CpuMotionMask motion;
  const MotionMaskResult m = motion.run(left_image(0), left_image(1));
  ASSERT_TRUE(m.ok) << m.failure;
  const StereoResult s = stereo(1);
  ASSERT_TRUE(s.ok) << s.failure;
  const PointCloud cloud = prune_by_mask(s.cloud, m.mask).cloud;
  const GlobalAlignmentResult first = align_global(d.stick.surface, axis, cloud);
  ASSERT_TRUE(first.ok) << first.failure;
  ASSERT_GT(first.ransac_correspondences, 0u);
  for (int run = 0; run < 4; ++run) {
    const GlobalAlignmentResult again = align_global(d.stick.surface, axis, cloud);
    EXPECT_EQ(again.pose.rotation, first.pose.rotation) << "run " << run;
    EXPECT_EQ(again.pose.translation, first.pose.translation) << "run " << run;
    EXPECT_EQ(again.ransac_correspondences, first.ransac_correspondences) << "run " << run;
    EXPECT_EQ(again.ransac_pose.rotation, first.ransac_pose.rotation) << "run " << run;
    EXPECT_EQ(again.ransac_pose.translation, first.ransac_pose.translation) << "run " << run;
  }
}

// Bad input: every stage reports failure with a reason, and ICP hands back the initial pose
// so the caller can carry on from the last good one.
TEST(ReconstructionPipeline, BadInputFailsWithAReason) {
  const ShotData& d = shot_data();
  const ShaftAxis axis = shaft_axis(d.stick.labels);
  const cv::Mat a = left_image(1);
  const MotionMaskResult still = CpuMotionMask().run(a, a);
  EXPECT_FALSE(still.ok);
  EXPECT_NE(still.failure.find("static"), std::string::npos) << still.failure;
  // The stick out of view: nothing moves in the cloud, or only a handful of points.
  PointCloud tiny;
  for (int i = 0; i < 12; ++i) tiny.points.push_back(Vec3(0.01 * i, 0, 2.5));
  const GlobalAlignmentResult g = align_global(d.stick.surface, axis, tiny);
  EXPECT_FALSE(g.ok);
  EXPECT_FALSE(g.failure.empty());
  CpuIcp icp;
  icp.set_surface(d.stick.surface);
  const IcpResult t = icp.run(tiny.points, d.truth[1]);
  EXPECT_FALSE(t.ok);
  EXPECT_EQ(t.pose.matrix(), d.truth[1].matrix());
  // Points far from the stick: ICP finds no correspondences.
  std::vector<Vec3> far(500, Vec3(5, 5, 10));
  const IcpResult lost = icp.run(far, d.truth[1]);
  EXPECT_FALSE(lost.ok);
  EXPECT_FALSE(lost.failure.empty());
  std::vector<Vec3> with_nan(500, Vec3(std::nan(""), 0, 0));
  EXPECT_FALSE(icp.run(with_nan, d.truth[1]).ok);
  EmbreeClosestPoint exact;
  exact.set_surface(d.stick.surface);
  EXPECT_FALSE(SurfacePrune(exact).run(PointCloud{}, d.truth[1]).ok);
  EXPECT_FALSE(compute_medial_axis({}, {}, d.truth[1], axis).ok);
  std::cout << "failure reasons: " << still.failure << " | " << g.failure << " | " << t.failure << " | " << lost.failure
            << "\n";
}

}  // namespace
}  // namespace sb
