#include "viewer/scene.h"

#include <Eigen/Geometry>
#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>

#include "geometry/rigid_fit.h"

namespace sb::viewer {
namespace {

double radians(double deg) { return deg * std::numbers::pi / 180.0; }

std::array<float, 3> to_float(const Vec3& v) {
  return {static_cast<float>(v.x()), static_cast<float>(v.y()), static_cast<float>(v.z())};
}

}  // namespace

std::array<float, 3> colour_map(double t) {
  constexpr std::array<std::array<float, 3>, 5> stops = {{{0.15f, 0.30f, 0.85f},
                                                          {0.10f, 0.75f, 0.85f},
                                                          {0.20f, 0.80f, 0.25f},
                                                          {0.95f, 0.85f, 0.15f},
                                                          {0.90f, 0.15f, 0.10f}}};
  const double x = std::clamp(t, 0.0, 1.0) * (stops.size() - 1);
  const std::size_t i = std::min<std::size_t>(static_cast<std::size_t>(x), stops.size() - 2);
  const float f = static_cast<float>(x - static_cast<double>(i));
  std::array<float, 3> out{};
  for (int c = 0; c < 3; ++c) out[c] = stops[i][c] + f * (stops[i + 1][c] - stops[i][c]);
  return out;
}

std::vector<std::int32_t> grip_vertices(const TriangleMesh& rest, double fraction) {
  const std::size_t n = rest.vertices.size();
  if (n == 0) return {};
  Vec3 mean = Vec3::Zero();
  for (const Vec3& v : rest.vertices) mean += v;
  mean /= static_cast<double>(n);
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (const Vec3& v : rest.vertices) cov += (v - mean) * (v - mean).transpose();
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(cov);
  const Vec3 axis = eig.eigenvectors().col(2);  // largest eigenvalue: the long axis
  double lo = 1e30, hi = -1e30;
  for (const Vec3& v : rest.vertices) lo = std::min(lo, (v - mean).dot(axis)), hi = std::max(hi, (v - mean).dot(axis));
  const double cut = fraction * (hi - lo);
  // Spread across the axis near each end: the blade (65 mm tall) is wider than the butt (30 mm).
  const auto spread = [&](bool low_end) {
    double r = 0;
    for (const Vec3& v : rest.vertices) {
      const double t = (v - mean).dot(axis);
      if (low_end ? t <= lo + cut : t >= hi - cut) r = std::max(r, ((v - mean) - t * axis).norm());
    }
    return r;
  };
  const bool grip_low = spread(true) <= spread(false);
  std::vector<std::int32_t> out;
  for (std::size_t i = 0; i < n; ++i) {
    const double t = (rest.vertices[i] - mean).dot(axis);
    if (grip_low ? t <= lo + cut : t >= hi - cut) out.push_back(static_cast<std::int32_t>(i));
  }
  return out;
}

std::vector<Vec3> rest_fitted_to(const TriangleMesh& mesh, const TriangleMesh& rest,
                                 const std::vector<std::int32_t>& anchor) {
  const std::size_t n = std::min(mesh.vertices.size(), rest.vertices.size());
  if (n == 0) return {};
  std::vector<Vec3> from, to;
  for (const std::int32_t i : anchor) {
    if (i >= 0 && static_cast<std::size_t>(i) < n) {
      from.push_back(rest.vertices[static_cast<std::size_t>(i)]);
      to.push_back(mesh.vertices[static_cast<std::size_t>(i)]);
    }
  }
  if (from.size() < 3) {
    from.assign(rest.vertices.begin(), rest.vertices.begin() + static_cast<std::ptrdiff_t>(n));
    to.assign(mesh.vertices.begin(), mesh.vertices.begin() + static_cast<std::ptrdiff_t>(n));
  }
  const RigidPose pose = fit_rigid(from, to);
  std::vector<Vec3> out(n);
  for (std::size_t i = 0; i < n; ++i) out[i] = pose.apply(rest.vertices[i]);
  return out;
}

std::vector<double> deflection_from_rest(const TriangleMesh& mesh, const TriangleMesh& rest,
                                         const std::vector<std::int32_t>& anchor) {
  const std::vector<Vec3> fitted = rest_fitted_to(mesh, rest, anchor);
  std::vector<double> out(mesh.vertices.size(), 0.0);
  for (std::size_t i = 0; i < fitted.size(); ++i) out[i] = (mesh.vertices[i] - fitted[i]).norm();
  return out;
}

DrawMesh make_ghost_lines(const std::vector<Vec3>& positions, const std::vector<Triangle>& triangles) {
  constexpr std::array<float, 3> kGhost = {0.80f, 0.80f, 0.82f};
  DrawMesh out;
  out.vertices.reserve(positions.size());
  for (const Vec3& p : positions) out.vertices.push_back({to_float(p), {0, 0, 0}, kGhost});
  std::vector<std::pair<std::uint32_t, std::uint32_t>> edges;
  edges.reserve(triangles.size() * 3);
  for (const Triangle& t : triangles) {
    for (int e = 0; e < 3; ++e) {
      const auto a = static_cast<std::uint32_t>(t[e]), b = static_cast<std::uint32_t>(t[(e + 1) % 3]);
      if (a < positions.size() && b < positions.size()) edges.emplace_back(std::min(a, b), std::max(a, b));
    }
  }
  std::sort(edges.begin(), edges.end());
  edges.erase(std::unique(edges.begin(), edges.end()), edges.end());
  for (const auto& [a, b] : edges) out.indices.insert(out.indices.end(), {a, b});
  return out;
}

DrawMesh make_cloud_points(const PointCloud& cloud) {
  constexpr std::array<float, 3> kCloud = {1.0f, 0.35f, 0.85f};  // magenta: no colour_map value
  DrawMesh out;
  out.vertices.reserve(cloud.points.size());
  for (std::size_t i = 0; i < cloud.points.size(); ++i) {
    out.vertices.push_back({to_float(cloud.points[i]), {0, 0, 0}, kCloud});
    out.indices.push_back(static_cast<std::uint32_t>(i));
  }
  return out;
}

DrawMesh make_curve_lines(const FittedCurve& curve, int samples) {
  constexpr std::array<float, 3> kCurve = {1.0f, 0.2f, 0.8f};  // magenta: in no colour map, 8-bit exact
  DrawMesh out;
  const int n = std::max(2, samples);
  for (int i = 0; i < n; ++i) {
    const ShaftCurve& c = curve.axis;
    const double s = c.s_min + (c.s_max - c.s_min) * i / (n - 1);
    out.vertices.push_back({to_float(c.at(s)), {0, 0, 0}, kCurve});
    if (i > 0) out.indices.insert(out.indices.end(), {static_cast<std::uint32_t>(i - 1), static_cast<std::uint32_t>(i)});
  }
  return out;
}

std::vector<double> strain_per_vertex(const std::vector<Tet>& tets, const std::vector<double>& tet_strain,
                                      std::size_t vertex_count) {
  std::vector<double> out(vertex_count, 0.0);
  for (std::size_t t = 0; t < tets.size() && t < tet_strain.size(); ++t) {
    const bool valid = std::all_of(tets[t].begin(), tets[t].end(),
                                   [&](std::int32_t v) { return v >= 0 && static_cast<std::size_t>(v) < vertex_count; });
    if (!valid) continue;
    for (const std::int32_t v : tets[t]) out[static_cast<std::size_t>(v)] = std::max(out[static_cast<std::size_t>(v)], tet_strain[t]);
  }
  return out;
}

DrawMesh make_draw_mesh(const TriangleMesh& mesh, const std::vector<double>& values, double max_value) {
  constexpr std::array<float, 3> kNoValue = {0.55f, 0.55f, 0.55f};
  std::vector<Vec3> normals(mesh.vertices.size(), Vec3::Zero());
  for (const Triangle& t : mesh.triangles) {
    const Vec3& a = mesh.vertices[t[0]];
    // Area-weighted: the cross product's length is twice the area.
    const Vec3 n = (mesh.vertices[t[1]] - a).cross(mesh.vertices[t[2]] - a);
    for (const std::int32_t v : t) normals[v] += n;
  }
  DrawMesh out;
  out.vertices.reserve(mesh.vertices.size());
  for (std::size_t i = 0; i < mesh.vertices.size(); ++i) {
    const double length = normals[i].norm();
    const Vec3 n = length > 0 ? Vec3(normals[i] / length) : Vec3::UnitZ();
    const double d = i < values.size() ? values[i] : 0.0;
    const std::array<float, 3> colour = values.empty() ? kNoValue : colour_map(max_value > 0 ? d / max_value : 0);
    out.vertices.push_back({to_float(mesh.vertices[i]), to_float(n), colour});
  }
  out.indices.reserve(mesh.triangles.size() * 3);
  for (const Triangle& t : mesh.triangles) {
    for (const std::int32_t v : t) out.indices.push_back(static_cast<std::uint32_t>(v));
  }
  return out;
}

ViewPreset parse_view(const std::string& name) {
  if (name == "front") return ViewPreset::front;
  if (name == "side") return ViewPreset::side;
  if (name == "orbit") return ViewPreset::orbit;
  throw std::invalid_argument("unknown view '" + name + "': use front, side or orbit");
}

void Bounds::add(const TriangleMesh& mesh) {
  for (const Vec3& v : mesh.vertices) min = min.cwiseMin(v), max = max.cwiseMax(v);
}

Camera orbit_camera(const Eigen::Vector3d& target, double distance, double yaw_deg, double pitch_deg) {
  // Yaw 0, pitch 0 is camera 0's own direction (+z); up is -y.
  const double yaw = radians(yaw_deg), pitch = radians(pitch_deg);
  const Eigen::Vector3d forward(std::sin(yaw) * std::cos(pitch), std::sin(pitch), std::cos(yaw) * std::cos(pitch));
  Camera c;
  c.target = target;
  c.eye = target - distance * forward;
  c.up = Eigen::Vector3d(0, -1, 0);
  c.near_m = std::max(1e-3, distance * 0.02);
  c.far_m = distance * 20;
  return c;
}

Camera frame_camera(const Bounds& bounds, ViewPreset view, double aspect, double orbit_deg) {
  const Eigen::Vector3d center = bounds.empty() ? Eigen::Vector3d::Zero() : Eigen::Vector3d(0.5 * (bounds.min + bounds.max));
  const Eigen::Vector3d half = bounds.empty() ? Eigen::Vector3d::Constant(0.5) : Eigen::Vector3d(0.5 * (bounds.max - bounds.min));
  double yaw = orbit_deg, pitch = 20;  // orbit: from above (pitch > 0 looks toward +y, down)
  if (view == ViewPreset::front) yaw = 0, pitch = 0;
  if (view == ViewPreset::side) yaw = -90, pitch = 0;
  // The nearest distance at which every corner of the box is inside 90% of the field of view.
  const Camera unit = orbit_camera(center, 1, yaw, pitch);
  const Eigen::Vector3d f = (unit.target - unit.eye).normalized();
  const Eigen::Vector3d r = (-unit.up).cross(f).normalized();
  const Eigen::Vector3d d = f.cross(r);
  const double tan_y = std::tan(radians(unit.fov_y_deg) / 2) * 0.9, tan_x = tan_y * aspect;
  double distance = 1.1 * std::max(1e-3, half.norm());  // keeps the whole box beyond the near plane
  for (int corner = 0; corner < 8; ++corner) {
    const Eigen::Vector3d p((corner & 1) ? half.x() : -half.x(), (corner & 2) ? half.y() : -half.y(),
                            (corner & 4) ? half.z() : -half.z());
    distance = std::max({distance, std::abs(p.dot(r)) / tan_x - p.dot(f), std::abs(p.dot(d)) / tan_y - p.dot(f)});
  }
  return orbit_camera(center, distance, yaw, pitch);
}

Eigen::Matrix4d view_projection(const Camera& camera, double aspect) {
  const Eigen::Vector3d f = (camera.target - camera.eye).normalized();
  const Eigen::Vector3d down = -camera.up.normalized();
  const Eigen::Vector3d r = down.cross(f).normalized();  // x right, y down, z forward: right-handed
  const Eigen::Vector3d d = f.cross(r);
  Eigen::Matrix4d view = Eigen::Matrix4d::Identity();
  view.row(0).head<3>() = r.transpose();
  view.row(1).head<3>() = d.transpose();
  view.row(2).head<3>() = f.transpose();
  view.block<3, 1>(0, 3) = -(view.topLeftCorner<3, 3>() * camera.eye);
  const double ty = 1.0 / std::tan(radians(camera.fov_y_deg) / 2);
  const double n = camera.near_m, fa = camera.far_m;
  Eigen::Matrix4d proj = Eigen::Matrix4d::Zero();
  proj(0, 0) = ty / aspect;
  proj(1, 1) = ty;
  proj(2, 2) = fa / (fa - n);
  proj(2, 3) = -fa * n / (fa - n);
  proj(3, 2) = 1;
  return proj * view;
}

Eigen::Vector3d project_to_pixel(const Eigen::Matrix4d& vp, const Vec3& p, int width, int height) {
  const Eigen::Vector4d clip = vp * p.homogeneous();
  return {(clip.x() / clip.w() + 1) * 0.5 * width, (clip.y() / clip.w() + 1) * 0.5 * height, clip.w()};
}

}  // namespace sb::viewer
