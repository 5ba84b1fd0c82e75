// The least-squares rigid move of one point set onto another (Kabsch: centroids, then the
// rotation from the SVD of their cross-covariance, never a reflection).
#pragma once

#include <cstdint>
#include <vector>

#include "geometry/types.h"

namespace sb {

// The rotation part of m (polar decomposition: Newton, or the SVD). Where det(m) <= 0 the singular
// vector of the smallest singular value is flipped, so the result is always a proper rotation.
Eigen::Matrix3d polar_rotation(const Eigen::Matrix3d& m);

// The pose P minimizing sum |P(from[i]) - to[i]|^2 over the pairs (from[i], to[i]). Sizes must
// match; fewer than 3 pairs, or sizes that differ, give the identity.
RigidPose fit_rigid(const std::vector<Vec3>& from, const std::vector<Vec3>& to);
// The same over the pairs (from[i], to[i]) of the listed indices only (a blade's vertices).
RigidPose fit_rigid(const std::vector<Vec3>& from, const std::vector<Vec3>& to, const std::vector<std::int32_t>& indices);

// The pose with `rotation` that best moves `from` onto `to`: it maps from's centroid onto to's.
// Sizes must match; none gives the rotation alone.
RigidPose with_rotation(const Eigen::Matrix3d& rotation, const std::vector<Vec3>& from, const std::vector<Vec3>& to);

// The rotation that rolls about `axis` as `roll` does but turns `axis` onto `pointing`: `roll`,
// then the shortest turn from roll * axis onto `pointing`. A swing with another's roll.
Eigen::Matrix3d with_axis_onto(const Eigen::Matrix3d& roll, const Vec3& axis, const Vec3& pointing);

}  // namespace sb
