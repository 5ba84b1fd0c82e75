#include "reconstruction/icp.h"

#include <Eigen/Cholesky>
#include <Eigen/Geometry>

#include <cmath>
#include <optional>

#include "geometry/parallel.h"
#include "geometry/stats.h"
#include "reconstruction/internal.h"

namespace sb {

using detail::Clock;

namespace detail {

IcpStart icp_start(const std::vector<Vec3>& input, const RigidPose& initial, const IcpOptions& options,
                   Clock::time_point start) {
  IcpStart s;
  s.cloud.reserve(input.size());
  for (const Vec3& p : input)
    if (p.allFinite()) s.cloud.push_back(p);
  s.result.pose = initial;
  s.result.points = s.cloud.size();
  if (s.cloud.size() < options.min_points)
    s.result = icp_failed(s.result, initial,
                          std::to_string(s.cloud.size()) + " finite cloud points, fewer than " +
                              std::to_string(options.min_points) + " (the stick out of view?)",
                          start);
  return s;
}

IcpResult icp_failed(IcpResult result, const RigidPose& initial, const std::string& why, Clock::time_point start) {
  result.ok = false;
  result.failure = "icp: " + why;
  result.pose = initial;
  result.wall_ms = ms_since(start);
  return result;
}

IcpResult icp_finished(IcpResult result, const IcpSums& sums, const IcpOptions& options, const RigidPose& initial,
                       Clock::time_point start) {
  result.inliers = static_cast<std::size_t>(std::llround(sums.inliers));
  result.fitness = result.points > 0 ? sums.inliers / static_cast<double>(result.points) : 0.0;
  result.rmse = sums.inliers > 0 ? std::sqrt(sums.inlier_squared / sums.inliers) : 0.0;
  if (result.fitness < options.min_fitness)
    return icp_failed(result, initial,
                      "fitness " + std::to_string(result.fitness) + " below " + std::to_string(options.min_fitness),
                      start);
  result.ok = true;
  result.wall_ms = ms_since(start);
  return result;
}

}  // namespace detail

IcpResult CpuIcp::run(const std::vector<Vec3>& input, const RigidPose& initial, DeviceCloud*) {
  const auto start = Clock::now();
  const IcpOptions& o = options();
  detail::IcpStart started = detail::icp_start(input, initial, o, start);
  if (!started.result.failure.empty()) return started.result;
  const std::vector<Vec3>& cloud = started.cloud;
  IcpResult& result = started.result;
  const RigidPose to_template = initial.inverse();
  Vec3 centre = Vec3::Zero();
  for (const Vec3& p : cloud) centre += to_template.apply(p);
  centre /= static_cast<double>(cloud.size());

  RigidPose pose = initial;
  std::vector<Searched> searched(cloud.size());
  for (int it = 0; it < o.max_iterations; ++it) {
    const IcpSums sums = accumulate(cloud, pose, centre, searched);
    result.iterations = it + 1;
    if (sums.inliers < 6)
      return detail::icp_failed(result, initial, "no correspondences within " + std::to_string(o.max_distance) + " m",
                                start);
    const Eigen::LDLT<Eigen::Matrix<double, 6, 6>> ldlt(sums.JtJ);
    if (ldlt.info() != Eigen::Success || !ldlt.isPositive())
      return detail::icp_failed(result, initial, "degenerate normal equations", start);
    const Eigen::Matrix<double, 6, 1> x = ldlt.solve(-sums.Jtr);
    if (!x.allFinite()) return detail::icp_failed(result, initial, "degenerate normal equations", start);
    const Vec3 omega = x.head<3>(), v = x.tail<3>();
    const double angle = omega.norm();
    const Eigen::Matrix3d dR =
        angle > 0 ? Eigen::AngleAxisd(angle, omega / angle).toRotationMatrix() : Eigen::Matrix3d::Identity();
    // Template-frame update p' = dR (p - c) + c + v, applied after camera -> template.
    RigidPose delta;
    delta.rotation = dR;
    delta.translation = centre - dR * centre + v;
    pose = pose * delta.inverse();
    if (angle < o.rotation_tolerance && v.norm() < o.translation_tolerance) {
      result.converged = true;
      break;
    }
  }
  result.pose = pose;
  return detail::icp_finished(result, accumulate(cloud, pose, centre, searched), o, initial, start);
}

IcpSums CpuIcp::accumulate(const std::vector<Vec3>& cloud, const RigidPose& pose, const Vec3& centre,
                           std::vector<Searched>& searched) {
  const RigidPose to_template = pose.inverse();
  const double cutoff = options().max_distance;
  const double longest_edge = closest_.model().longest_edge;
  // Embree is asked whether anything lies within twice the cut-off: a point with nothing that
  // near (most of a moving cloud is the player) needs no search until it has moved by a cut-off,
  // which ICP's updates within a frame seldom add up to.
  const double reach = 2 * cutoff;
  std::vector<SurfacePoint> correspondences(cloud.size());
  std::vector<Vec3> points(cloud.size());
  parallel_for(cloud.size(), [&](std::size_t begin, std::size_t end) {
    for (std::size_t i = begin; i < end; ++i) {
      points[i] = to_template.apply(cloud[i]);
      Searched& last = searched[i];
      const double moved = (points[i] - last.at).norm();
      if (std::max(last.beyond, last.nearest.nearest - longest_edge) - moved >= cutoff) continue;  // triangle -1: left out
      if (std::optional<SurfacePoint> q = closest_.closest_from(points[i], moved, last.nearest, &last.chosen)) {
        correspondences[i] = *q;
        continue;
      }
      // Nothing within the reach: left out until it has moved by reach - cutoff.
      if (!closest_.any_within(points[i], reach)) {
        last = {points[i], {}, reach, {}};
        continue;
      }
      correspondences[i] = closest_.closest(points[i], &last.nearest, &last.chosen);
      last.at = points[i];
      last.beyond = 0;
    }
  });
  // Summed in point order, whatever the threads.
  IcpSums s;
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    const SurfacePoint& q = correspondences[i];
    if (q.triangle < 0) continue;
    const double d = q.distance;
    if (!(d < cutoff)) continue;
    const Vec3& p = points[i];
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
