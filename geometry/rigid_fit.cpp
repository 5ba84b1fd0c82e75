#include "geometry/rigid_fit.h"

#include <Eigen/SVD>

namespace sb {

Eigen::Matrix3d polar_rotation(const Eigen::Matrix3d& m) {
  // Square 3x3: the QR preconditioner only costs time.
  const Eigen::JacobiSVD<Eigen::Matrix3d, Eigen::NoQRPreconditioner> svd(m, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d u = svd.matrixU();
  const Eigen::Matrix3d& v = svd.matrixV();
  if ((u * v.transpose()).determinant() < 0.0) u.col(2) = -u.col(2);  // smallest singular value last
  return u * v.transpose();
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
