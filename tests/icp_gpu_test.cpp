// Parity of the GPU ICP with its CPU reference (reconstruction/icp.h).
#include <gtest/gtest.h>

#include <cmath>
#include <iostream>

#include "pipeline/parity.h"
#include "reconstruction/device_cloud.h"
#include "reconstruction/icp.h"
#include "runtime/context.h"
#include "reconstruction_support.h"
#include "runtime_gpu_test.h"

namespace sb {
namespace {

using IcpGpu = gpu::testing::GpuTest;
using sb::testing::procedural_template;

// ICP: the CPU's loop, and the GPU's on the device in one submission (double sums in a fixed
// tree order, LDL^T, the update's sine by its series). From a pose 1 degree (about the shaft's
// middle) and 6 mm off, both must reach the truth within 1 mm RMS over the template's vertices.
// Two GPU runs must agree bit for bit (no atomics).
TEST_F(IcpGpu, MatchesCpuAndRepeatsExactly) {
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
  // apart).
  EXPECT_EQ(g.iterations, c.iterations);
  EXPECT_TRUE(parity::kIcpTranslation.within(0, 1000 * (g.pose.translation - c.pose.translation).norm()));
  EXPECT_TRUE(parity::kIcpRotation.within(0, rotation_between_deg(g.pose, c.pose)));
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

  // A resident cloud (DeviceCloud, as the pipeline shares it): the same result, bit for bit;
  // uploaded with the first run that reads it, not again by the next.
  DeviceCloud resident(context());
  resident.set(cloud);
  const gpu::GpuCounters resident_before = context().counters();
  const IcpResult r1 = gpu_icp.run(cloud, start, &resident);
  const gpu::GpuCounters first = context().counters() - resident_before;
  const IcpResult r2 = gpu_icp.run(cloud, start, &resident);
  const gpu::GpuCounters second = context().counters() - resident_before - first;
  EXPECT_EQ(r1.pose.matrix(), g.pose.matrix());
  EXPECT_EQ(r2.pose.matrix(), g.pose.matrix());
  EXPECT_EQ(r1.iterations, g.iterations);
  EXPECT_EQ(first.bytes_up - second.bytes_up, 32 * cloud.size());
  std::vector<Vec3> other_cloud = cloud;
  other_cloud.pop_back();
  EXPECT_THROW(gpu_icp.run(other_cloud, start, &resident), std::logic_error);
}

}  // namespace
}  // namespace sb
