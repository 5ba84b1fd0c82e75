// Parity of every GPU reconstruction stage with its CPU reference, on lavapipe (or any Vulkan
// device), same inputs for both. Each tolerance is stated where it is checked.
#include <gtest/gtest.h>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include <chrono>
#include <iostream>
#include <random>

#include "reconstruction/curve_ransac.h"
#include "reconstruction/icp.h"
#include "reconstruction/motion_mask.h"
#include "reconstruction/surface.h"
#include "reconstruction_support.h"
#include "runtime_gpu_test.h"

namespace sb {
namespace {

using ReconstructionGpu = gpu::testing::GpuTest;
using sb::testing::procedural_template;

// Two frames: noisy still background, a bright bar that moves 3 px.
std::pair<cv::Mat, cv::Mat> moving_bar_pair(int width, int height) {
  cv::Mat a(height, width, CV_8UC1), b;
  cv::RNG rng(7);
  rng.fill(a, cv::RNG::UNIFORM, 40, 60);
  b = a.clone();
  cv::Mat noise(height, width, CV_8UC1);
  rng.fill(noise, cv::RNG::UNIFORM, 0, 5);
  b += noise;  // sensor noise below the threshold
  cv::line(a, {100, 50}, {500, 400}, cv::Scalar(200), 7);
  cv::line(b, {103, 50}, {503, 400}, cv::Scalar(200), 7);
  return {a, b};
}

// Motion mask: integer arithmetic on both sides, so the masks must be identical.
TEST_F(ReconstructionGpu, MotionMaskMatchesCpuBitForBit) {
  const auto [a, b] = moving_bar_pair(671, 607);  // odd sizes: the last word is partial
  CpuMotionMask cpu;
  GpuMotionMask gpu_mask(context());
  const MotionMaskResult c = cpu.run(a, b), g = gpu_mask.run(a, b);
  ASSERT_TRUE(c.ok) << c.failure;
  ASSERT_TRUE(g.ok) << g.failure;
  EXPECT_EQ(cv::countNonZero(c.mask != g.mask), 0);
  EXPECT_EQ(c.moving_pixels, g.moving_pixels);
  EXPECT_GT(c.moving_pixels, 3000u);
  std::cout << "motion mask 671x607: cpu " << c.wall_ms << " ms, gpu " << g.wall_ms << " ms wall ("
            << g.gpu_ms.value_or(-1) << " ms dispatch), moving " << g.moving_pixels << "\n";
  // All static: the frame fails with the reason.
  const MotionMaskResult still = gpu_mask.run(a, a);
  EXPECT_FALSE(still.ok);
  EXPECT_NE(still.failure.find("static"), std::string::npos) << still.failure;
}

// Correspondences: the same nearest-vertices + one-rings algorithm; the GPU searches in float
// and finishes the point on the triangle it picked in double on the device, the CPU does all
// in double. The triangle may differ only at a near-tie of the float search.
TEST_F(ReconstructionGpu, SurfaceCorrespondencesMatchCpu) {
  const StickTemplate& stick = procedural_template();
  const RigidPose pose = sb::testing::viewing_pose(stick.labels);
  std::vector<Vec3> points = sb::testing::visible_cloud(stick.surface, pose, 4000, 0.004, 3);
  points.push_back(pose.apply(stick.surface.vertices[0]));  // exactly on a vertex
  CpuSurfaceCorrespondence cpu;
  GpuSurfaceCorrespondence gpu_corr(context());
  cpu.set_surface(stick.surface);
  gpu_corr.set_surface(stick.surface);
  const CorrespondenceResult c = cpu.run(points, pose), g = gpu_corr.run(points, pose);
  ASSERT_EQ(g.closest.size(), points.size());
  // Where the two pick the same triangle the outputs are the same to double rounding (the
  // device's transform of the point rounds as the host's: measured 6e-16).
  std::size_t differing = 0;
  double worst = 0;
  for (std::size_t i = 0; i < points.size(); ++i) {
    if (g.closest[i].triangle != c.closest[i].triangle) {
      ++differing;
      continue;
    }
    worst = std::max({worst, std::abs(g.closest[i].distance - c.closest[i].distance),
                      (g.closest[i].point - c.closest[i].point).norm(), (g.closest[i].normal - c.closest[i].normal).norm()});
  }
  EXPECT_LE(differing, points.size() / 1000) << "a float search may pick another triangle only at a near-tie";
  EXPECT_LT(worst, 1e-12);
  std::cout << "correspondences " << points.size() << " pts: cpu " << c.wall_ms << " ms, gpu " << g.wall_ms
            << " ms wall, " << differing << " different triangles, largest difference elsewhere " << worst << "\n";
}

// Second pruning: GPU (nearest vertex + one-ring, float) against the exact closest point from
// Embree. Keep decisions must agree for every point farther than 0.3 mm from the threshold;
// distances of points within 2 x threshold agree to 0.3 mm (the one-ring misses the exact
// closest triangle only for points off a vertex by more than about an edge length).
TEST_F(ReconstructionGpu, SurfacePruneMatchesEmbree) {
  const StickTemplate& stick = procedural_template();
  const RigidPose pose = sb::testing::viewing_pose(stick.labels);
  PointCloud cloud;
  cloud.points = sb::testing::visible_cloud(stick.surface, pose, 3000, 0.006, 4);
  std::mt19937 rng(5);
  std::normal_distribution<double> glove(0, 0.04);
  const Vec3 hand = pose.apply(stick.labels.butt_end + 0.5 * stick.labels.axis_direction);
  for (int i = 0; i < 600; ++i) cloud.points.push_back(hand + Vec3(glove(rng), glove(rng), glove(rng)));
  EmbreeClosestPoint exact;
  GpuSurfaceCorrespondence gpu_corr(context());
  exact.set_surface(stick.surface);
  gpu_corr.set_surface(stick.surface);
  SurfacePruneOptions options;
  SurfacePrune cpu_prune(exact, options), gpu_prune(gpu_corr, options);
  const SurfacePruneResult c = cpu_prune.run(cloud, pose), g = gpu_prune.run(cloud, pose);
  ASSERT_TRUE(c.ok) << c.failure;
  ASSERT_TRUE(g.ok) << g.failure;
  std::size_t disagree = 0;
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    const double dc = c.distances[i], dg = g.distances[i];
    if (dc < 2 * options.max_distance) {
      EXPECT_NEAR(dg, dc, 3e-4) << "point " << i;
    }
    EXPECT_GE(dg, dc - 2e-6) << "the exact closest point cannot be farther, point " << i;
    const bool kc = dc <= options.max_distance, kg = dg <= options.max_distance;
    if (kc != kg) {
      ++disagree;
      EXPECT_LT(std::abs(dc - options.max_distance), 3e-4) << "point " << i;
    }
  }
  std::cout << "prune " << cloud.size() << " pts: embree " << c.wall_ms << " ms, gpu " << g.wall_ms << " ms; kept "
            << c.kept.size() << " / " << g.kept.size() << ", " << disagree << " decisions differ\n";
  // The empty cloud fails with the reason.
  const SurfacePruneResult empty = gpu_prune.run(PointCloud{}, pose);
  EXPECT_FALSE(empty.ok);
  EXPECT_FALSE(empty.failure.empty());
}

// ICP: the CPU's loop, and the GPU's on the device in one submission (double sums in a fixed
// tree order, LDL^T, the update's sine by its series). From a pose 1 degree (about the shaft's
// middle) and 6 mm off, both must reach the truth within 1 mm RMS over the template's vertices.
// Two GPU runs must agree bit for bit (no atomics).
TEST_F(ReconstructionGpu, IcpMatchesCpuAndRepeatsExactly) {
  const StickTemplate& stick = procedural_template();
  const RigidPose truth = sb::testing::viewing_pose(stick.labels);
  const std::vector<Vec3> cloud = sb::testing::visible_cloud(stick.surface, truth, 3000, 0.002, 6);
  // 1 degree about the shaft's middle (most of one frame of the swing at 275 fps) and 6 mm.
  RigidPose turn;
  turn.rotation = Eigen::AngleAxisd(1.0 * M_PI / 180, Vec3(1, 2, 3).normalized()).toRotationMatrix();
  const Vec3 mid = truth.apply(stick.labels.butt_end + 0.5 * stick.labels.shaft_length * stick.labels.axis_direction);
  turn.translation = mid - turn.rotation * mid + Vec3(0.004, -0.003, 0.003);
  const RigidPose start = turn * truth;
  CpuIcp cpu;
  GpuIcp gpu_icp(context());
  cpu.set_surface(stick.surface);
  gpu_icp.set_surface(stick.surface);
  const gpu::GpuCounters before = context().counters();
  const IcpResult c = cpu.run(cloud, start), g = gpu_icp.run(cloud, start);
  const gpu::GpuCounters one_run = context().counters() - before;
  const IcpResult g2 = gpu_icp.run(cloud, start);
  // Every iteration in one submission; back comes the state (pose, sums, status): 400 bytes.
  EXPECT_EQ(one_run.submissions, 1u);
  EXPECT_EQ(one_run.waits, 1u);
  EXPECT_LE(one_run.bytes_down, 400u);
  EXPECT_TRUE(c.converged);
  EXPECT_EQ(g.converged, c.converged);
  ASSERT_TRUE(c.ok) << c.failure;
  ASSERT_TRUE(g.ok) << g.failure;
  const auto& v = stick.surface.vertices;
  EXPECT_LT(sb::testing::vertex_rms(v, c.pose, truth), 1e-3);
  EXPECT_LT(sb::testing::vertex_rms(v, g.pose, truth), 1e-3);
  // Double sums over correspondences finished alike, in another order: the same iterates to
  // rounding but where a float search picks another triangle at a near-tie (measured 7e-16 m
  // apart; with the sums in float on the GPU the bound was 5e-5 m).
  EXPECT_EQ(g.iterations, c.iterations);
  EXPECT_LT(sb::testing::vertex_rms(v, g.pose, c.pose), 1e-8);
  EXPECT_EQ(g.inliers, c.inliers);
  EXPECT_NEAR(g.rmse, c.rmse, 1e-9);
  EXPECT_EQ(g.pose.matrix(), g2.pose.matrix());
  std::cout << "icp 3000 pts: cpu " << c.wall_ms << " ms (" << c.iterations << " it), gpu " << g.wall_ms << " ms ("
            << g.iterations << " it, " << g.gpu_ms.value_or(-1) << " ms dispatch); start error "
            << 1000 * sb::testing::vertex_rms(v, start, truth) << " mm, final cpu "
            << 1000 * sb::testing::vertex_rms(v, c.pose, truth) << " gpu " << 1000 * sb::testing::vertex_rms(v, g.pose, truth)
            << " mm, rmse " << c.rmse * 1000 << " / " << g.rmse * 1000 << " mm, poses "
            << sb::testing::vertex_rms(v, g.pose, c.pose) << " m apart\n";
  // A tiny cloud fails with the reason and hands back the initial pose.
  const IcpResult tiny = gpu_icp.run({cloud.begin(), cloud.begin() + 20}, start);
  EXPECT_FALSE(tiny.ok);
  EXPECT_FALSE(tiny.failure.empty());
  EXPECT_EQ(tiny.pose.matrix(), start.matrix());
}

// Curve RANSAC: the scorer uses only correctly rounded +, -, * with contraction off on both
// sides, so every hypothesis' inlier count is equal and the same hypothesis wins.
TEST_F(ReconstructionGpu, CurveRansacPicksTheSameHypothesis) {
  std::mt19937 rng(9);
  std::normal_distribution<double> noise(0, 0.0015);
  std::vector<double> s;
  std::vector<Vec3> points;
  for (int i = 0; i < 74; ++i) {
    const double t = 0.02 * i;
    s.push_back(t);
    Vec3 p(0.3 + t, 0.1 - 0.05 * t * t, 2.7 + 0.02 * t);
    p += Vec3(noise(rng), noise(rng), noise(rng));
    if (i % 9 == 4) p += Vec3(0, 0.03, 0.02);  // glove-like outliers
    points.push_back(p);
  }
  CpuCurveRansac cpu;
  GpuCurveRansac gpu_ransac(context());
  const CurveRansacResult c = cpu.run(s, points), g = gpu_ransac.run(s, points);
  ASSERT_TRUE(c.ok) << c.failure;
  ASSERT_TRUE(g.ok) << g.failure;
  EXPECT_EQ(c.scores, g.scores);
  EXPECT_EQ(c.best_hypothesis, g.best_hypothesis);
  EXPECT_EQ(c.inliers, g.inliers);
  double worst = 0;
  for (int i = 0; i < 74; ++i) {
    const double t = 0.02 * i;
    worst = std::max(worst, (g.curve.at(t) - Vec3(0.3 + t, 0.1 - 0.05 * t * t, 2.7 + 0.02 * t)).norm());
  }
  EXPECT_LT(worst, 0.002);
  std::cout << "curve ransac 74 pts x 30000: cpu " << c.wall_ms << " ms, gpu " << g.wall_ms << " ms ("
            << g.gpu_ms.value_or(-1) << " ms dispatch); winner " << g.best_hypothesis << " with " << g.best_inliers
            << " inliers, max error " << worst * 1000 << " mm\n";
  const CurveRansacResult few = gpu_ransac.run({0, 1, 2}, {Vec3::Zero(), Vec3::Ones(), Vec3::UnitX()});
  EXPECT_FALSE(few.ok);
}

}  // namespace
}  // namespace sb
