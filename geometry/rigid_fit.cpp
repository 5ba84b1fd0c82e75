#include "geometry/rigid_fit.h"

#include <Eigen/LU>
#include <Eigen/SVD>

#include <cmath>

namespace sb {

namespace {

Eigen::Matrix3d polar_rotation_svd(const Eigen::Matrix3d& m) {
  // Square 3x3: the QR preconditioner only costs time.
  const Eigen::JacobiSVD<Eigen::Matrix3d, Eigen::NoQRPreconditioner> svd(m, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d u = svd.matrixU();
  const Eigen::Matrix3d& v = svd.matrixV();
  if ((u * v.transpose()).determinant() < 0.0) u.col(2) = -u.col(2);  // smallest singular value last
  return u * v.transpose();
}

}  // namespace

Eigen::Matrix3d polar_rotation(const Eigen::Matrix3d& m) {
  // Newton's iteration X <- (g X + X^-T / g) / 2 with Higham's scaling g (1 once X is near a
  // rotation): quadratic, a few 3x3 inverses, where the SVD's sweeps cost several times more
  // (the bend step takes a polar factor per tet per outer iteration). With det(m) <= 0 it would
  // end on a reflection, and near a singular m it is slow: there, and where it does not
  // settle, the SVD.
  const double det = m.determinant();
  if (det > 1e-12 * m.squaredNorm() * m.norm()) {
    Eigen::Matrix3d x = m;
    for (int step = 0; step < 20; ++step) {
      const Eigen::Matrix3d inverse_t = x.inverse().transpose();
      const double g = std::sqrt(inverse_t.norm() / x.norm());
      const Eigen::Matrix3d next = 0.5 * (g * x + inverse_t / g);
      const double change = (next - x).norm();
      x = next;
      if (!x.allFinite()) break;
      if (change <= 1e-14) return x;
    }
  }
  return polar_rotation_svd(m);
}

namespace {

Vec3 centroid(const std::vector<Vec3>& points) {
  Vec3 sum = Vec3::Zero();
  for (const Vec3& p : points) sum += p;
  return sum / static_cast<double>(points.size());
}

}  // namespace

RigidPose fit_rigid(const std::vector<Vec3>& from, const std::vector<Vec3>& to) {
  RigidPose pose;
  if (from.size() < 3 || from.size() != to.size()) return pose;
  const Vec3 mean_from = centroid(from), mean_to = centroid(to);
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (std::size_t i = 0; i < from.size(); ++i) cov += (to[i] - mean_to) * (from[i] - mean_from).transpose();
  pose.rotation = polar_rotation(cov);
  pose.translation = mean_to - pose.rotation * mean_from;
  return pose;
}

RigidPose fit_rigid(const std::vector<Vec3>& from, const std::vector<Vec3>& to, const std::vector<std::int32_t>& indices) {
  std::vector<Vec3> from_listed, to_listed;
  from_listed.reserve(indices.size());
  to_listed.reserve(indices.size());
  for (const std::int32_t i : indices) {
    from_listed.push_back(from[static_cast<std::size_t>(i)]);
    to_listed.push_back(to[static_cast<std::size_t>(i)]);
  }
  return fit_rigid(from_listed, to_listed);
}

RigidPose with_rotation(const Eigen::Matrix3d& rotation, const std::vector<Vec3>& from, const std::vector<Vec3>& to) {
  RigidPose pose;
  pose.rotation = rotation;
  if (!from.empty() && from.size() == to.size()) pose.translation = centroid(to) - rotation * centroid(from);
  return pose;
}

Eigen::Matrix3d with_axis_onto(const Eigen::Matrix3d& roll, const Vec3& axis, const Vec3& pointing) {
  return Eigen::Quaterniond::FromTwoVectors(roll * axis, pointing).toRotationMatrix() * roll;
}

}  // namespace sb
