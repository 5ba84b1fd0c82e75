// The CPU ICP (reconstruction/icp.h) against known poses: a visible-side cloud of the posed
// procedural template, ICP started off that pose, and clouds it must refuse.
#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <cmath>
#include <iostream>
#include <limits>
#include <random>

#include "geometry/parallel.h"
#include "reconstruction/icp.h"
#include "reconstruction_support.h"

namespace sb {
namespace {

using sb::testing::procedural_template;
using sb::testing::vertex_rms;

constexpr double kNoise = 0.001;  // m, per axis: the cloud's noise

Vec3 mid_shaft(const TemplateLabels& labels) {
  return labels.butt_end + 0.5 * labels.shaft_length * labels.axis_direction.normalized();
}

Vec3 heel(const TemplateLabels& labels) {
  return labels.butt_end + labels.shaft_length * labels.axis_direction.normalized();
}

// A start for ICP, in the template frame: turned by `degrees` about `axis` through `pivot`,
// then moved by `shift` (m).
struct Offset {
  double degrees;
  Vec3 axis, pivot, shift;
  RigidPose applied_to(const RigidPose& truth) const {
    RigidPose local;
    local.rotation = Eigen::AngleAxisd(degrees * M_PI / 180, axis.normalized()).toRotationMatrix();
    local.translation = pivot - local.rotation * pivot + shift;
    return truth * local;
  }
};

struct Scene {
  const StickTemplate& stick = procedural_template();
  RigidPose truth = sb::testing::viewing_pose(stick.labels);
  std::vector<Vec3> cloud = sb::testing::visible_cloud(stick.surface, truth, 3000, kNoise, 21);
};

// Starts 0.5 to 3 degrees and 4.6 to 5.4 mm off (6 to 42 mm RMS over the template's vertices)
// that move the blade across the stick plane by less than half its 8 mm thickness: farther,
// its visible face can settle on its back face, a minimum of the unsigned distance ICP
// minimizes (from the GPU parity test's start, 1 degree about the mid-shaft, which turns the
// toe 17 mm, and 6 mm, ICP ends on this cloud 2.1 degrees rolled about the shaft, 2.4 mm RMS
// off). The turns are in the stick plane, about the heel and the toe, and a small one about
// the mid-shaft; the shifts are at most 2 mm across the plane.
std::vector<Offset> starts(const TemplateLabels& labels) {
  const Vec3 across = labels.plane_normal.normalized(), along = labels.axis_direction.normalized(),
             blade = labels.blade_direction.normalized();
  return {
      {3.0, across, heel(labels), 0.003 * along - 0.004 * blade + 0.002 * across},
      {2.0, across, labels.blade_end, -0.004 * along + 0.003 * blade - 0.002 * across},
      {0.5, Vec3(1, 2, 3), mid_shaft(labels), 0.002 * along + 0.004 * blade - 0.001 * across},
  };
}

// From each start ICP converges under its 30-iteration cap to the truth: the template's
// vertices within 0.5 mm RMS of where the truth puts them, the mid-shaft within 0.5 mm, the
// rotation within 0.1 degrees. What is left is the noise's: the same from every start (the
// three final poses within 0.01 mm RMS of each other), and over seven cloud seeds measured
// 0.07 to 0.33 mm RMS, up to 0.33 mm at the mid-shaft and 0.052 degrees (0.12 mm, 0.08 mm and
// 0.010 degrees with this one). Every point is an inlier (1 mm noise against the 20 mm
// cut-off): fitness 1. The RMSE is the noise's component along the surface normal, sigma:
// within 20% of it (measured 0.97 mm; 0.97 to 1.00 over the seeds).
TEST(Icp, RecoversThePoseFromAFewMillimetresAndDegreesOff) {
  const Scene s;
  CpuIcp icp;
  icp.set_surface(s.stick.surface);
  const auto& v = s.stick.surface.vertices;
  const Vec3 mid = mid_shaft(s.stick.labels);
  std::vector<RigidPose> finals;
  for (const Offset& offset : starts(s.stick.labels)) {
    const RigidPose start = offset.applied_to(s.truth);
    const IcpResult r = icp.run(s.cloud, start);
    ASSERT_TRUE(r.ok) << r.failure;
    const double rms_mm = 1000 * vertex_rms(v, r.pose, s.truth);
    const double mid_mm = 1000 * (r.pose.apply(mid) - s.truth.apply(mid)).norm();
    const double deg = rotation_between_deg(r.pose, s.truth);
    std::cout << "start " << offset.degrees << " deg, " << 1000 * vertex_rms(v, start, s.truth) << " mm RMS: "
              << r.iterations << " it, " << r.wall_ms << " ms; final " << rms_mm << " mm RMS, mid-shaft " << mid_mm
              << " mm, " << deg << " deg; fitness " << r.fitness << ", rmse " << 1000 * r.rmse << " mm\n";
    EXPECT_TRUE(r.converged);
    EXPECT_LT(r.iterations, icp.options().max_iterations);
    EXPECT_LT(rms_mm, 0.5);
    EXPECT_LT(mid_mm, 0.5);
    EXPECT_LT(deg, 0.1);
    EXPECT_EQ(r.points, s.cloud.size());
    EXPECT_EQ(r.inliers, s.cloud.size());
    EXPECT_DOUBLE_EQ(r.fitness, 1.0);
    EXPECT_NEAR(r.rmse, kNoise, 0.2 * kNoise);
    finals.push_back(r.pose);
  }
  for (std::size_t i = 1; i < finals.size(); ++i) {
    const double apart_mm = 1000 * vertex_rms(v, finals[i], finals[0]);
    EXPECT_LT(apart_mm, 0.01) << "start " << i;
    std::cout << "final poses " << i << " and 0: " << apart_mm << " mm RMS apart\n";
  }
}

// Capped: with max_iterations 2 the first start stops at 2 iterations, not converged, and that
// is no failure (every point is still an inlier).
TEST(Icp, StopsAtTheIterationCap) {
  const Scene s;
  IcpOptions options;
  options.max_iterations = 2;
  CpuIcp icp(options);
  icp.set_surface(s.stick.surface);
  const RigidPose start = starts(s.stick.labels).front().applied_to(s.truth);
  const IcpResult r = icp.run(s.cloud, start);
  EXPECT_TRUE(r.ok) << r.failure;
  EXPECT_EQ(r.iterations, 2);
  EXPECT_FALSE(r.converged);
  std::cout << "capped at 2: " << 1000 * vertex_rms(s.stick.surface.vertices, r.pose, s.truth) << " mm RMS\n";
}

// With the player beside the stick (points 1 to 8 cm off it, some inside the 2 cm cut-off,
// most beyond, which CpuIcp skips while they stay far) the pose is the same bit for bit on 1
// and on 3 threads, and still the truth's.
TEST(Icp, TheSameOnAnyThreadCountWithThePlayerBeside) {
  const Scene s;
  std::vector<Vec3> cloud = s.cloud;
  std::mt19937 rng(4);
  std::uniform_real_distribution<double> off(0.01, 0.08);
  std::normal_distribution<double> direction(0, 1);
  for (std::size_t i = 0; i < s.cloud.size(); i += 2) {
    const Vec3 d = Vec3(direction(rng), direction(rng), direction(rng)).normalized();
    cloud.push_back(s.cloud[i] + off(rng) * d);
  }
  CpuIcp icp;
  icp.set_surface(s.stick.surface);
  const RigidPose start = starts(s.stick.labels).front().applied_to(s.truth);
  set_worker_threads(1);
  const IcpResult one = icp.run(cloud, start);
  set_worker_threads(3);
  const IcpResult three = icp.run(cloud, start);
  set_worker_threads(0);
  ASSERT_TRUE(one.ok) << one.failure;
  ASSERT_TRUE(three.ok) << three.failure;
  EXPECT_EQ(one.pose.rotation, three.pose.rotation);
  EXPECT_EQ(one.pose.translation, three.pose.translation);
  EXPECT_EQ(one.iterations, three.iterations);
  EXPECT_EQ(one.inliers, three.inliers);
  const double rms_mm = 1000 * vertex_rms(s.stick.surface.vertices, one.pose, s.truth);
  std::cout << "with " << cloud.size() - s.cloud.size() << " player points: " << one.iterations << " it, "
            << rms_mm << " mm RMS off the truth, fitness " << one.fitness << "\n";
  EXPECT_LT(rms_mm, 2.0);
}

// A cloud ICP cannot use fails with the reason and hands back the initial pose: too few
// (finite) points, points far from the surface, and a cloud mostly off the stick (fitness
// below 0.3).
TEST(Icp, UnusableCloudsFailWithAReason) {
  const Scene s;
  CpuIcp icp;
  icp.set_surface(s.stick.surface);
  const RigidPose& start = s.truth;
  const auto expect_failure = [&](const IcpResult& r, const std::string& reason) {
    EXPECT_FALSE(r.ok);
    EXPECT_NE(r.failure.find(reason), std::string::npos) << r.failure;
    EXPECT_EQ(r.pose.matrix(), start.matrix());
    std::cout << r.failure << "\n";
  };
  // 99 points (the minimum is 100); and 150 of which 60 are NaN.
  expect_failure(icp.run({s.cloud.begin(), s.cloud.begin() + 99}, start), "99 finite cloud points, fewer than 100");
  std::vector<Vec3> with_nan(s.cloud.begin(), s.cloud.begin() + 150);
  for (std::size_t i = 0; i < 60; ++i) with_nan[2 * i].x() = std::numeric_limits<double>::quiet_NaN();
  expect_failure(icp.run(with_nan, start), "90 finite cloud points");
  // 100 finite points are enough.
  EXPECT_TRUE(icp.run({s.cloud.begin(), s.cloud.begin() + 100}, start).ok);
  // Every point 1 m from the stick, far past the 20 mm cut-off.
  std::vector<Vec3> far;
  for (const Vec3& p : s.cloud) far.push_back(p + Vec3(0, 1, 0));
  expect_failure(icp.run(far, start), "no correspondences");
  // 800 points on the stick and 2200 a metre off it: fitness 800 / 3000 = 0.27 < 0.3.
  std::vector<Vec3> mostly_off(s.cloud);
  for (std::size_t i = 800; i < mostly_off.size(); ++i) mostly_off[i] += Vec3(0, 1, 0);
  const IcpResult off = icp.run(mostly_off, start);
  expect_failure(off, "fitness");
  EXPECT_EQ(off.inliers, 800u);
}

}  // namespace
}  // namespace sb
