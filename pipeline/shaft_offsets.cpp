#include "pipeline/shaft_offsets.h"

#include "geometry/rigid_fit.h"

#include <algorithm>

#include <Eigen/Geometry>
#include <Eigen/LU>

namespace sb {

AxialFrame axial_frame(const StickTemplate& stick) {
  const Vec3 d = stick.labels.axis_direction.normalized();
  AxialFrame frame;
  frame.s.reserve(stick.surface.vertices.size());
  frame.rest_offset.reserve(stick.surface.vertices.size());
  for (const Vec3& x : stick.surface.vertices) {
    const double s = (x - stick.labels.butt_end).dot(d);
    frame.s.push_back(s);
    frame.rest_offset.push_back(x - (stick.labels.butt_end + s * d));
  }
  return frame;
}

std::vector<Eigen::Matrix3d> vertex_rotations(const TetMesh& rest, const std::vector<Vec3>& positions) {
  std::vector<Eigen::Matrix3d> sum(rest.vertices.size(), Eigen::Matrix3d::Zero());
  for (const Tet& t : rest.tets) {
    const auto at = [&](const std::vector<Vec3>& v, int k) { return v[static_cast<std::size_t>(t[static_cast<std::size_t>(k)])]; };
    Eigen::Matrix3d dm, ds;
    for (int k = 0; k < 3; ++k) {
      dm.col(k) = at(rest.vertices, k + 1) - at(rest.vertices, 0);
      ds.col(k) = at(positions, k + 1) - at(positions, 0);
    }
    const double volume = std::abs(dm.determinant()) / 6.0;
    const Eigen::Matrix3d f = ds * dm.inverse();
    for (std::int32_t v : t) sum[static_cast<std::size_t>(v)] += volume * f;
  }
  std::vector<Eigen::Matrix3d> rotations;
  rotations.reserve(sum.size());
  for (const Eigen::Matrix3d& f : sum) rotations.push_back(polar_rotation(f));
  return rotations;
}

std::vector<Eigen::Matrix3d> swing_rotations(const TetMesh& rest, const std::vector<Vec3>& positions,
                                             const Vec3& axis_direction, const std::vector<std::int32_t>& roll_vertices) {
  const Eigen::Matrix3d rigid = fit_rigid(rest.vertices, positions, roll_vertices).rotation;
  const Vec3 axis = axis_direction.normalized();
  std::vector<Eigen::Matrix3d> out = vertex_rotations(rest, positions);
  for (Eigen::Matrix3d& local : out) local = with_axis_onto(rigid, axis, local * axis);
  return out;
}

std::vector<Vec3> deformed_offsets(const AxialFrame& frame, const std::vector<Eigen::Matrix3d>& rotations) {
  std::vector<Vec3> out(frame.rest_offset.size());
  for (std::size_t v = 0; v < out.size(); ++v) out[v] = rotations[v] * frame.rest_offset[v];
  return out;
}

fem::StickTargets stick_targets(const ShaftCurve& curve, const AxialFrame& frame, const std::vector<Vec3>& offsets,
                                const std::vector<std::int32_t>& line_vertices,
                                const std::vector<std::int32_t>& blade_vertices, const std::vector<Vec3>& positions) {
  // Only the line vertices from the butt-most slice on. Above it (past the top hand) the curve
  // goes straight along its end tangent, a guess that the stiff line would force on the shaft:
  // on straight frames that bowed the shaft by 2 to 3.5 mm at the butt, and on release frames it
  // swung the butt 20 to 50 mm off. The shaft is unloaded there, so its own stiffness carries
  // it straight on. Toward the blade the line keeps its targets: the blade's load bends the
  // shaft down to the hosel, which the free beam would not follow (dropping them there too
  // put the six shots' maximum A-C angle up to 0.15 degrees lower). A curve over a short part
  // of the shaft keeps every target: its continuation is then most of what holds the line.
  const auto s_of = [&](std::int32_t v) { return frame.s[static_cast<std::size_t>(v)]; };
  const auto [first, last] = std::minmax_element(line_vertices.begin(), line_vertices.end(),
                                                 [&](std::int32_t a, std::int32_t b) { return s_of(a) < s_of(b); });
  const bool drop_butt = !line_vertices.empty() &&
                         curve.s_max - curve.s_min >= kButtFreeCurveShare * (s_of(*last) - s_of(*first));
  fem::StickTargets targets;
  for (std::int32_t v : line_vertices) {
    const auto i = static_cast<std::size_t>(v);
    if (drop_butt && s_of(v) < curve.s_min) continue;
    targets.line_vertices.push_back(v);
    targets.line_curve_points.push_back(curve.at(s_of(v)) + offsets[i]);
  }
  for (std::int32_t v : blade_vertices) {
    targets.blade_vertices.push_back(v);
    targets.blade_targets.push_back(positions[static_cast<std::size_t>(v)]);
  }
  return targets;
}

std::vector<std::int32_t> blade_constraint_vertices(const TemplateLabels& labels, std::size_t vertex_count) {
  std::vector<bool> on_line(vertex_count, false);
  for (std::int32_t v : labels.constraint_line) on_line[static_cast<std::size_t>(v)] = true;
  std::vector<std::int32_t> held;
  for (std::int32_t v : labels.blade_vertices)
    if (!on_line[static_cast<std::size_t>(v)]) held.push_back(v);
  return held;
}

}  // namespace sb
