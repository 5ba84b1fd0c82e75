// Shared by the reconstruction tests: the procedural template, visible-side clouds sampled from
// it, a synthetic shot cached per process, poses and centrelines from the truth.
#pragma once

#include <unistd.h>

#include <Eigen/Geometry>

#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "geometry/types.h"
#include "reconstruction/medial_axis.h"
#include "stick_template/procedural.h"
#include "stick_template/stick_template.h"

namespace sb::testing {

inline const StickTemplate& procedural_template() {
  static const StickTemplate stick = build_template(make_procedural_stick(StickParams{})).stick;
  return stick;
}

inline ShaftAxis shaft_axis(const TemplateLabels& labels) {
  return {labels.butt_end, labels.axis_direction.normalized(), labels.shaft_length};
}

// A pose that puts the template about 2.7 m in front of camera 0, shaft across the view.
inline RigidPose viewing_pose(const TemplateLabels& labels, double yaw_deg = 10, double roll_deg = 25) {
  RigidPose pose;
  pose.rotation = (Eigen::AngleAxisd(yaw_deg * M_PI / 180, Vec3::UnitY()) *
                   Eigen::AngleAxisd(roll_deg * M_PI / 180, Vec3::UnitX()))
                      .toRotationMatrix();
  const Vec3 mid = labels.butt_end + 0.5 * labels.shaft_length * labels.axis_direction.normalized();
  pose.translation = Vec3(0, 0, 2.7) - pose.rotation * mid;
  return pose;
}

// Points on the camera-facing side of the posed template surface (area-weighted), with noise.
inline std::vector<Vec3> visible_cloud(const TriangleMesh& surface, const RigidPose& pose, std::size_t count,
                                       double noise_sigma, unsigned seed) {
  std::mt19937 rng(seed);
  std::vector<double> area;
  std::vector<std::size_t> faces;
  for (std::size_t t = 0; t < surface.triangles.size(); ++t) {
    const auto& f = surface.triangles[t];
    const Vec3 a = pose.apply(surface.vertices[static_cast<std::size_t>(f[0])]);
    const Vec3 b = pose.apply(surface.vertices[static_cast<std::size_t>(f[1])]);
    const Vec3 c = pose.apply(surface.vertices[static_cast<std::size_t>(f[2])]);
    const Vec3 n = (b - a).cross(c - a);
    if (n.dot(-a) <= 0) continue;  // faces away from the camera at the origin
    faces.push_back(t);
    area.push_back(0.5 * n.norm());
  }
  std::discrete_distribution<std::size_t> pick(area.begin(), area.end());
  std::uniform_real_distribution<double> u(0, 1);
  std::normal_distribution<double> noise(0, noise_sigma);
  std::vector<Vec3> out;
  for (std::size_t i = 0; i < count; ++i) {
    const auto& f = surface.triangles[faces[pick(rng)]];
    double r1 = u(rng), r2 = u(rng);
    if (r1 + r2 > 1) r1 = 1 - r1, r2 = 1 - r2;
    const Vec3 a = surface.vertices[static_cast<std::size_t>(f[0])];
    const Vec3 p = a + r1 * (surface.vertices[static_cast<std::size_t>(f[1])] - a) +
                   r2 * (surface.vertices[static_cast<std::size_t>(f[2])] - a);
    out.push_back(pose.apply(p) + Vec3(noise(rng), noise(rng), noise(rng)));
  }
  return out;
}

inline double rotation_error_deg(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
  return Eigen::AngleAxisd(a.transpose() * b).angle() * 180 / M_PI;
}

// RMS distance (m) between the template's vertices placed by two poses: a pose error in mm
// that weighs rotation by the stick's size.
inline double vertex_rms(const std::vector<Vec3>& vertices, const RigidPose& a, const RigidPose& b) {
  double sq = 0;
  for (const Vec3& v : vertices) sq += (a.apply(v) - b.apply(v)).squaredNorm();
  return std::sqrt(sq / static_cast<double>(vertices.size()));
}

// Rows of SHOT/truth/poses.csv: template -> camera 0.
inline std::vector<RigidPose> read_truth_poses(const std::filesystem::path& shot) {
  std::ifstream in(shot / "truth" / "poses.csv");
  std::string line;
  std::getline(in, line);
  std::vector<RigidPose> poses;
  while (std::getline(in, line)) {
    std::stringstream ss(line);
    std::string cell;
    std::getline(ss, cell, ',');
    Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 4; ++c) {
        std::getline(ss, cell, ',');
        m(r, c) = std::stod(cell);
      }
    poses.push_back(RigidPose::from_matrix(m));
  }
  return poses;
}

// The truth centreline: per axial slice of the template's shaft vertices, the centroid of the
// same vertices in the (bent, posed) truth mesh, which has the template's topology.
struct Centreline {
  std::vector<double> s;
  std::vector<Vec3> points;
  // Distance from x to the polyline.
  double distance(const Vec3& x) const {
    double best = 1e9;
    for (std::size_t i = 0; i + 1 < points.size(); ++i) {
      const Vec3 d = points[i + 1] - points[i];
      const double t = std::clamp((x - points[i]).dot(d) / d.squaredNorm(), 0.0, 1.0);
      best = std::min(best, (points[i] + t * d - x).norm());
    }
    return best;
  }
  // The centreline at axial position s (linear between slices).
  Vec3 at(double q) const {
    for (std::size_t i = 0; i + 1 < s.size(); ++i)
      if (q <= s[i + 1]) {
        const double t = std::clamp((q - s[i]) / (s[i + 1] - s[i]), 0.0, 1.0);
        return points[i] + t * (points[i + 1] - points[i]);
      }
    return points.back();
  }
};

inline Centreline truth_centreline(const StickTemplate& stick, const std::vector<Vec3>& truth_vertices,
                                   double slice = 0.02) {
  const ShaftAxis axis = shaft_axis(stick.labels);
  const int n = static_cast<int>(axis.length / slice);
  std::vector<Vec3> sum(static_cast<std::size_t>(n), Vec3::Zero());
  std::vector<int> count(static_cast<std::size_t>(n), 0);
  for (std::int32_t v : stick.labels.shaft_vertices) {
    const double s = (stick.surface.vertices[static_cast<std::size_t>(v)] - axis.origin).dot(axis.direction);
    const int k = static_cast<int>(s / slice);
    if (k < 0 || k >= n) continue;
    sum[static_cast<std::size_t>(k)] += truth_vertices[static_cast<std::size_t>(v)];
    ++count[static_cast<std::size_t>(k)];
  }
  Centreline c;
  for (int k = 0; k < n; ++k) {
    if (count[static_cast<std::size_t>(k)] < 8) continue;
    c.s.push_back((k + 0.5) * slice);
    c.points.push_back(sum[static_cast<std::size_t>(k)] / count[static_cast<std::size_t>(k)]);
  }
  return c;
}

}  // namespace sb::testing
