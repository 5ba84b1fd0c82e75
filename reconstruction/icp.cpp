#include "reconstruction/icp.h"

#include <Eigen/Cholesky>
#include <Eigen/Geometry>

#include <cmath>

#include "reconstruction/internal.h"

namespace sb {

using detail::Clock;
using detail::ms_since;

namespace {

std::vector<Vec3> finite_points(const std::vector<Vec3>& cloud) {
  std::vector<Vec3> out;
  out.reserve(cloud.size());
  for (const Vec3& p : cloud)
    if (p.allFinite()) out.push_back(p);
  return out;
}

}  // namespace

IcpResult IcpStage::run(const std::vector<Vec3>& input, const RigidPose& initial) {
  const auto start = Clock::now();
  IcpResult result;
  result.pose = initial;
  const std::vector<Vec3> cloud = finite_points(input);
  result.points = cloud.size();
  const auto fail = [&](std::string why) {
    result.ok = false;
    result.failure = "icp: " + std::move(why);
    result.pose = initial;
    result.wall_ms = ms_since(start);
    return result;
  };
  if (cloud.size() < options_.min_points) {
    return fail(std::to_string(cloud.size()) + " finite cloud points, fewer than " + std::to_string(options_.min_points) +
                " (the stick out of view?)");
  }
  begin(cloud);
  const RigidPose to_template = initial.inverse();
  Vec3 centre = Vec3::Zero();
  for (const Vec3& p : cloud) centre += to_template.apply(p);
  centre /= static_cast<double>(cloud.size());

  RigidPose pose = initial;
  double gpu_ms = 0;
  IcpSums sums;
  for (int it = 0; it < options_.max_iterations; ++it) {
    sums = accumulate(cloud, pose, centre, gpu_ms);
    result.iterations = it + 1;
    if (sums.inliers < 6) return fail("no correspondences within " + std::to_string(options_.max_distance) + " m");
    const Eigen::LDLT<Eigen::Matrix<double, 6, 6>> ldlt(sums.JtJ);
    if (ldlt.info() != Eigen::Success || !ldlt.isPositive()) return fail("degenerate normal equations");
    const Eigen::Matrix<double, 6, 1> x = ldlt.solve(-sums.Jtr);
    if (!x.allFinite()) return fail("degenerate normal equations (non-finite update)");
    const Vec3 omega = x.head<3>(), v = x.tail<3>();
    const double angle = omega.norm();
    const Eigen::Matrix3d dR =
        angle > 0 ? Eigen::AngleAxisd(angle, omega / angle).toRotationMatrix() : Eigen::Matrix3d::Identity();
    // Template-frame update p' = dR (p - c) + c + v, applied after camera -> template.
    RigidPose delta;
    delta.rotation = dR;
    delta.translation = centre - dR * centre + v;
    pose = pose * delta.inverse();
    if (angle < options_.rotation_tolerance && v.norm() < options_.translation_tolerance) {
      result.converged = true;
      break;
    }
  }
  sums = accumulate(cloud, pose, centre, gpu_ms);
  result.pose = pose;
  result.inliers = static_cast<std::size_t>(std::llround(sums.inliers));
  result.fitness = sums.inliers / static_cast<double>(cloud.size());
  result.rmse = sums.inliers > 0 ? std::sqrt(sums.inlier_squared / sums.inliers) : 0.0;
  if (gpu_ms > 0) result.gpu_ms = gpu_ms;
  if (result.fitness < options_.min_fitness) {
    IcpResult failed = fail("fitness " + std::to_string(result.fitness) + " below " + std::to_string(options_.min_fitness));
    failed.fitness = result.fitness;
    failed.rmse = result.rmse;
    failed.inliers = result.inliers;
    return failed;
  }
  result.ok = true;
  result.wall_ms = ms_since(start);
  return result;
}

IcpSums IcpStage::accumulate(const std::vector<Vec3>& cloud, const RigidPose& pose, const Vec3& centre,
                             double& gpu_ms) {
  correspond(cloud, pose, correspondences_, gpu_ms);
  IcpSums s;
  const RigidPose to_template = pose.inverse();
  const double cutoff = options_.max_distance;
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    const SurfacePoint& q = correspondences_[i];
    if (q.triangle < 0) continue;
    const double d = q.distance;
    if (!(d < cutoff)) continue;
    const Vec3 p = to_template.apply(cloud[i]);
    const double u = d / cutoff;
    const double w = (1 - u * u) * (1 - u * u);
    // The distance-to-surface gradient: along p - q (the face normal where q is inside a
    // face; the right direction where q is on an edge or a vertex).
    const Vec3 n = d > 1e-7 ? Vec3((p - q.point) / d) : q.normal;
    Eigen::Matrix<double, 6, 1> J;
    J.head<3>() = (p - centre).cross(n);
    J.tail<3>() = n;
    const double r = n.dot(p - q.point);
    s.JtJ.noalias() += w * J * J.transpose();
    s.Jtr += w * r * J;
    s.weight += w;
    s.inliers += 1;
    s.inlier_squared += d * d;
  }
  return s;
}

}  // namespace sb
