// The least-squares rigid move of one point set onto another (Kabsch: centroids, then the
// rotation from the SVD of their cross-covariance, never a reflection).
#pragma once

#include <vector>

#include "geometry/types.h"

namespace sb {

// The rotation part of m (polar decomposition: Newton, or the SVD). Where det(m) <= 0 the singular
// vector of the smallest singular value is flipped, so the result is always a proper rotation.
Eigen::Matrix3d polar_rotation(const Eigen::Matrix3d& m);

// The pose P minimizing sum |P(from[i]) - to[i]|^2 over the pairs (from[i], to[i]). Sizes must
// match; fewer than 3 pairs, or sizes that differ, give the identity.
RigidPose fit_rigid(const std::vector<Vec3>& from, const std::vector<Vec3>& to);

}  // namespace sb
