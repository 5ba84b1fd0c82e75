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

RigidPose fit_rigid(const std::vector<Vec3>& from, const std::vector<Vec3>& to) {
  RigidPose pose;
  if (from.size() < 3 || from.size() != to.size()) return pose;
  Vec3 mean_from = Vec3::Zero(), mean_to = Vec3::Zero();
  for (std::size_t i = 0; i < from.size(); ++i) mean_from += from[i], mean_to += to[i];
  mean_from /= static_cast<double>(from.size());
  mean_to /= static_cast<double>(to.size());
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (std::size_t i = 0; i < from.size(); ++i) cov += (to[i] - mean_to) * (from[i] - mean_from).transpose();
  pose.rotation = polar_rotation(cov);
  pose.translation = mean_to - pose.rotation * mean_from;
  return pose;
}

}  // namespace sb
