// Plain data types shared by every stage: meshes, tet meshes, point clouds, rigid poses.
// Positions are in meters. Indices are 0-based int32 (what GPU buffers and PLY files hold).
#pragma once

#include <algorithm>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <array>
#include <cstdint>
#include <numbers>
#include <vector>

namespace sb {

using Vec3 = Eigen::Vector3d;
using Triangle = std::array<std::int32_t, 3>;
using Tet = std::array<std::int32_t, 4>;

struct TriangleMesh {
  std::vector<Vec3> vertices;
  std::vector<Triangle> triangles;
};

// A tetrahedral mesh. Tets are oriented so that
// (v1 - v0) . ((v2 - v0) x (v3 - v0)) > 0.
struct TetMesh {
  std::vector<Vec3> vertices;
  std::vector<Tet> tets;
};

// The left-image pixel a stereo point came from.
struct Pixel {
  std::int32_t u = 0;
  std::int32_t v = 0;
  friend bool operator==(const Pixel&, const Pixel&) = default;
};

// A point cloud; normals and pixels are either empty or one per point.
struct PointCloud {
  std::vector<Vec3> points;
  std::vector<Vec3> normals;
  std::vector<Pixel> pixels;

  std::size_t size() const { return points.size(); }
  bool has_normals() const { return !normals.empty(); }
  bool has_pixels() const { return !pixels.empty(); }
};

// x_world = rotation * x_local + translation.
struct RigidPose {
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();
  Vec3 translation = Vec3::Zero();

  Vec3 apply(const Vec3& p) const { return rotation * p + translation; }
  RigidPose inverse() const {
    RigidPose inv;
    inv.rotation = rotation.transpose();
    inv.translation = -(inv.rotation * translation);
    return inv;
  }
  // (this * other).apply(p) == this->apply(other.apply(p))
  RigidPose operator*(const RigidPose& other) const {
    RigidPose out;
    out.rotation = rotation * other.rotation;
    out.translation = rotation * other.translation + translation;
    return out;
  }
  Eigen::Matrix4d matrix() const {
    Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
    m.topLeftCorner<3, 3>() = rotation;
    m.topRightCorner<3, 1>() = translation;
    return m;
  }
  static RigidPose from_matrix(const Eigen::Matrix4d& m) {
    RigidPose p;
    p.rotation = m.topLeftCorner<3, 3>();
    p.translation = m.topRightCorner<3, 1>();
    return p;
  }
};

// The angle in degrees of the rotation between two poses' rotations. By the quaternion's
// atan2, so it stays accurate near 0 where acos of the trace bottoms out at about 1e-6 deg.
inline double rotation_between_deg(const RigidPose& a, const RigidPose& b) {
  return Eigen::AngleAxisd(Eigen::Quaterniond(a.rotation.transpose() * b.rotation)).angle() * 180.0 / std::numbers::pi;
}

// Signed volume of a tet, positive for the orientation TetMesh requires.
inline double tet_volume(const Vec3& a, const Vec3& b, const Vec3& c, const Vec3& d) {
  return (b - a).dot((c - a).cross(d - a)) / 6.0;
}

// Signed volume over the longest edge cubed (a regular tet has 0.118). Below kFlatTetRatio in
// size a tet is flat: its stiffness would be garbage and its rotation undefined (the FEM
// rejects it; the template builder drops such slivers).
constexpr double kFlatTetRatio = 1e-6;
inline double tet_shape_ratio(const Vec3& a, const Vec3& b, const Vec3& c, const Vec3& d) {
  const Vec3* p[4] = {&a, &b, &c, &d};
  double longest = 0.0;
  for (int i = 0; i < 4; ++i)
    for (int j = i + 1; j < 4; ++j) longest = std::max(longest, (*p[i] - *p[j]).norm());
  return tet_volume(a, b, c, d) / (longest * longest * longest);
}

}  // namespace sb
