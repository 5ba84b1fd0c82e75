// Parity of the GPU second pruning and medial axis (GpuMedialAxis) with its CPU reference
// (CpuMedialAxis, reconstruction/medial_axis.h), on the same cloud and shape.
#include <gtest/gtest.h>

#include <iostream>
#include <random>

#include "pipeline/parity.h"
#include "reconstruction/medial_axis.h"
#include "reconstruction_support.h"
#include "runtime_gpu_test.h"

namespace sb {
namespace {

using MedialAxisGpu = gpu::testing::GpuTest;
using sb::testing::procedural_template;

struct PosedStick {
  MedialShape shape;
  TriangleMesh surface;       // posed
  std::vector<Vec3> offsets;  // from the axis, posed
};

// The template posed rigidly: each vertex's axial position and its offset from the rest axis
// turned with the pose (what deformed_offsets gives for a rigid move).
PosedStick posed_stick(const StickTemplate& stick, const RigidPose& pose) {
  PosedStick p;
  const Vec3 d = stick.labels.axis_direction.normalized();
  p.shape.shaft_length = stick.labels.shaft_length;
  p.surface.triangles = stick.surface.triangles;
  for (const Vec3& x : stick.surface.vertices) {
    const double s = (x - stick.labels.butt_end).dot(d);
    p.shape.axial_s.push_back(s);
    p.surface.vertices.push_back(pose.apply(x));
    p.offsets.push_back(pose.rotation * (x - (stick.labels.butt_end + s * d)));
  }
  return p;
}

// A cloud on the visible side with noise, a glove at the bottom hand, and points that are no
// number (the device cloud holds them too).
PointCloud shaft_cloud(const StickTemplate& stick, const RigidPose& pose, unsigned seed) {
  PointCloud cloud;
  cloud.points = sb::testing::visible_cloud(stick.surface, pose, 5000, 0.003, seed);
  std::mt19937 rng(seed);
  std::normal_distribution<double> glove(0, 0.03);
  const Vec3 hand = pose.apply(stick.labels.butt_end + 0.6 * stick.labels.axis_direction);
  for (int i = 0; i < 800; ++i) cloud.points.push_back(hand + Vec3(glove(rng), glove(rng), glove(rng)));
  cloud.points.push_back(Vec3::Constant(std::numeric_limits<double>::quiet_NaN()));
  for (std::size_t i = 0; i < cloud.points.size(); ++i) cloud.pixels.push_back({static_cast<std::int32_t>(i), 7});
  return cloud;
}

TEST_F(MedialAxisGpu, MatchesCpu) {
  const StickTemplate& stick = procedural_template();
  for (const unsigned seed : {3u, 11u}) {
    const RigidPose pose = sb::testing::viewing_pose(stick.labels, 5.0 + seed, 10.0 + 2 * seed);
    const PosedStick posed = posed_stick(stick, pose);
    const PointCloud cloud = shaft_cloud(stick, pose, seed);
    CpuMedialAxis cpu(posed.shape);
    GpuCurveRansac gpu_curve(context());
    GpuMedialAxis gpu_axis(context(), posed.shape, {}, {}, &gpu_curve);
    cpu.set_shape(posed.surface, posed.offsets);
    gpu_axis.set_shape(posed.surface, posed.offsets);
    const MedialStageResult c = cpu.run(cloud), g = gpu_axis.run(cloud);
    ASSERT_TRUE(c.prune.ok) << c.prune.failure;
    ASSERT_TRUE(g.prune.ok) << g.prune.failure;
    ASSERT_TRUE(c.medial.ok) << c.medial.failure;
    ASSERT_TRUE(g.medial.ok) << g.medial.failure;

    // Which points were kept: the same, but where the float search picks another triangle.
    std::vector<std::uint32_t> only;
    std::set_symmetric_difference(c.prune.kept.begin(), c.prune.kept.end(), g.prune.kept.begin(), g.prune.kept.end(),
                                  std::back_inserter(only));
    EXPECT_TRUE(parity::kClosestTriangle.within(static_cast<double>(cloud.size()),
                                                static_cast<double>(cloud.size() - only.size())))
        << only.size() << " of " << cloud.size() << " kept differently";
    ASSERT_EQ(g.prune.cloud.size(), g.prune.kept.size());
    for (std::size_t j = 0; j < g.prune.kept.size(); ++j) {
      EXPECT_EQ(g.prune.cloud.points[j], cloud.points[g.prune.kept[j]]);
      EXPECT_EQ(g.prune.cloud.pixels[j], cloud.pixels[g.prune.kept[j]]);
    }

    // Every slice: the same members, so the same count and verdict; its point and spread
    // within the table's bound.
    ASSERT_EQ(c.medial.slices.size(), g.medial.slices.size());
    double worst_point = 0, worst_spread = 0;
    for (std::size_t k = 0; k < c.medial.slices.size(); ++k) {
      const MedialSlice &a = c.medial.slices[k], &b = g.medial.slices[k];
      EXPECT_EQ(a.s, b.s);
      if (!only.empty()) continue;  // a point kept differently may move a slice
      EXPECT_EQ(a.count, b.count) << "slice " << k;
      EXPECT_EQ(a.kept, b.kept) << "slice " << k;
      worst_point = std::max(worst_point, 1000 * (a.point - b.point).norm());
      worst_spread = std::max(worst_spread, 1000 * std::abs(a.spread - b.spread));
    }
    EXPECT_TRUE(parity::kMedialAxis.within(0, worst_point)) << worst_point << " mm: " << parity::kMedialAxis.why;
    EXPECT_TRUE(parity::kMedialAxis.within(0, worst_spread)) << worst_spread << " mm";
    EXPECT_GE(c.medial.points.size(), 30u);

    // The curve's RANSAC, scored in the same submission on the device's kept slices: the
    // CPU's winner on the CPU's slices (parity::kCurveInliers; the input the device centres
    // rounds as the host's: doubles without contraction, then float).
    ASSERT_TRUE(g.curve.has_value());
    const CurveRansacResult cc = CpuCurveRansac().run(c.medial.s, c.medial.points);
    const CurveRansacResult gc = gpu_curve.run(g.medial.s, g.medial.points, g.curve);
    ASSERT_TRUE(cc.ok && gc.ok) << cc.failure << gc.failure;
    EXPECT_EQ(cc.best_hypothesis, gc.best_hypothesis);
    EXPECT_EQ(cc.best_inliers, gc.best_inliers);
    EXPECT_EQ(cc.best_sample, gc.best_sample);
    EXPECT_EQ(cc.inliers, gc.inliers);
    std::cout << "medial axis, seed " << seed << ": " << cloud.size() << " points, kept " << c.prune.kept.size() << " / "
              << g.prune.kept.size() << ", " << c.medial.points.size() << " slices kept of " << c.medial.slices.size()
              << "; largest difference: point " << worst_point << " mm, spread " << worst_spread << " mm; cpu "
              << c.prune.wall_ms + c.medial.wall_ms << " ms, gpu " << g.prune.wall_ms << " ms\n";
  }
}

// Too few points near the shape fail as the CPU's do; so does an empty cloud.
TEST_F(MedialAxisGpu, FailsAsTheCpuDoes) {
  const StickTemplate& stick = procedural_template();
  const RigidPose pose = sb::testing::viewing_pose(stick.labels);
  const PosedStick posed = posed_stick(stick, pose);
  CpuMedialAxis cpu(posed.shape);
  GpuMedialAxis gpu_axis(context(), posed.shape);
  cpu.set_shape(posed.surface, posed.offsets);
  gpu_axis.set_shape(posed.surface, posed.offsets);
  PointCloud far;
  for (int i = 0; i < 500; ++i) far.points.push_back(pose.apply(stick.labels.butt_end) + Vec3(0.5, 0.5 + 0.001 * i, 0));
  for (const PointCloud& cloud : {far, PointCloud{}}) {
    const MedialStageResult c = cpu.run(cloud), g = gpu_axis.run(cloud);
    EXPECT_FALSE(c.prune.ok);
    EXPECT_FALSE(g.prune.ok);
    EXPECT_EQ(c.prune.failure, g.prune.failure);
  }
  // Points on one end of the shaft only: kept, but too few slices.
  PointCloud butt;
  for (const Vec3& x : sb::testing::visible_cloud(stick.surface, pose, 4000, 0.0, 5))
    if ((pose.inverse().apply(x) - stick.labels.butt_end).dot(stick.labels.axis_direction.normalized()) < 0.1)
      butt.points.push_back(x);
  ASSERT_GT(butt.size(), 100u);
  const MedialStageResult c = cpu.run(butt), g = gpu_axis.run(butt);
  ASSERT_TRUE(c.prune.ok && g.prune.ok);
  EXPECT_FALSE(c.medial.ok);
  EXPECT_EQ(c.medial.failure, g.medial.failure);
}

}  // namespace
}  // namespace sb
