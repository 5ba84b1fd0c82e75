// Parity of the GPU surface correspondence (ICP's closest points, the second pruning) with its
// CPU references (reconstruction/surface_correspondence.h).
#include <gtest/gtest.h>

#include <iostream>
#include <random>

#include "pipeline/parity.h"
#include "reconstruction/surface_correspondence.h"
#include "reconstruction_support.h"
#include "runtime_gpu_test.h"

namespace sb {
namespace {

using SurfaceCorrespondenceGpu = gpu::testing::GpuTest;
using sb::testing::procedural_template;

// Correspondences: the same nearest-vertices + one-rings algorithm; the GPU searches in float
// and finishes the point on the triangle it picked in double on the device, the CPU does all
// in double. The triangle may differ only at a near-tie of the float search.
TEST_F(SurfaceCorrespondenceGpu, MatchesCpu) {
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
  EXPECT_TRUE(parity::kClosestTriangle.within(static_cast<double>(points.size()), static_cast<double>(points.size() - differing)))
      << differing << " of " << points.size() << ": " << parity::kClosestTriangle.why;
  EXPECT_TRUE(parity::kClosestPoint.within(0, worst)) << worst;
  std::cout << "correspondences " << points.size() << " pts: cpu " << c.wall_ms << " ms, gpu " << g.wall_ms
            << " ms wall, " << differing << " different triangles, largest difference elsewhere " << worst << "\n";
}

// Second pruning: GPU (the one-rings of the nearest vertices, searched in float) against the
// exact closest point from Embree. Keep decisions must agree for every point farther than 0.3 mm
// from the threshold; distances of points within 2 x threshold agree to 0.3 mm (the rings miss
// the exact closest triangle only for points off the surface by more than about an edge length).
TEST_F(SurfaceCorrespondenceGpu, PruneMatchesEmbree) {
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
  std::vector<bool> kept_cpu(cloud.size(), false), kept_gpu(cloud.size(), false);
  for (const std::uint32_t i : c.kept) kept_cpu[i] = true;
  for (const std::uint32_t i : g.kept) kept_gpu[i] = true;
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    const double dc = c.distances[i], dg = g.distances[i];
    // Embree's search stops at the cut-off: beyond it dc is the cut-off, a lower bound.
    if (kept_cpu[i]) {
      EXPECT_NEAR(dg, dc, 3e-4) << "point " << i;
    }
    EXPECT_GE(dg, dc - 2e-6) << "the exact closest point cannot be farther, point " << i;
    const bool kc = kept_cpu[i], kg = kept_gpu[i];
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

}  // namespace
}  // namespace sb
