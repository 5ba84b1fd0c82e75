#include "stick_template/labels.h"

#include "stick_template/surface.h"
#include "stick_template/template_error.h"

#include <Eigen/Eigenvalues>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

namespace sb {

namespace {

struct Line {
  Vec3 point;
  Vec3 direction;  // unit
};

// Principal axis of a point set.
Line fit_line(const std::vector<Vec3>& points) {
  Vec3 mean = Vec3::Zero();
  for (const Vec3& p : points) mean += p;
  mean /= static_cast<double>(points.size());
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (const Vec3& p : points) cov += (p - mean) * (p - mean).transpose();
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(cov);
  return {mean, eig.eigenvectors().col(2)};  // eigenvalues ascend
}

double mean_edge_length(const TriangleMesh& m) {
  double sum = 0;
  for (const Triangle& t : m.triangles)
    for (int k = 0; k < 3; ++k) sum += (m.vertices[t[k]] - m.vertices[t[(k + 1) % 3]]).norm();
  return sum / (3.0 * static_cast<double>(m.triangles.size()));
}

// Per vertex: position along the axis and offset from it.
struct AxisCoordinates {
  std::vector<double> s;
  std::vector<Vec3> offset;  // perpendicular to the axis
  double s_min = std::numeric_limits<double>::max();
  double s_max = std::numeric_limits<double>::lowest();
};

AxisCoordinates axis_coordinates(const std::vector<Vec3>& vertices, const Line& axis) {
  AxisCoordinates c;
  for (const Vec3& v : vertices) {
    const double s = (v - axis.point).dot(axis.direction);
    c.s.push_back(s);
    c.offset.push_back(v - axis.point - s * axis.direction);
    c.s_min = std::min(c.s_min, s);
    c.s_max = std::max(c.s_max, s);
  }
  return c;
}

// Largest distance from the axis among the vertices with s in [from, to).
double max_radius(const AxisCoordinates& c, double from, double to) {
  double r = 0;
  for (std::size_t i = 0; i < c.s.size(); ++i)
    if (c.s[i] >= from && c.s[i] < to) r = std::max(r, c.offset[i].norm());
  return r;
}

}  // namespace

void validate(const LabelOptions& o) {
  // The bend angles are A-B and A-C: fewer than three frames would fail every processed frame.
  if (o.marker_fractions.size() < 3 || o.marker_fractions.size() > 26)
    throw TemplateError("labels: give 3 to 26 marker fractions (A, B, C, ...: the bend angles are A-B and A-C), not " +
                        std::to_string(o.marker_fractions.size()));
  for (std::size_t i = 0; i < o.marker_fractions.size(); ++i) {
    const double f = o.marker_fractions[i];
    if (!(f > 0 && f < 1)) throw TemplateError("labels: marker fractions must lie strictly between 0 and 1");
    if (i > 0 && !(f > o.marker_fractions[i - 1]))
      throw TemplateError("labels: marker fractions must increase from the butt to the blade (A nearest the butt, e.g. 0.25 0.55 0.85)");
  }
  if (o.constraint_side != 1 && o.constraint_side != -1) throw TemplateError("labels: constraint_side must be +1 or -1");
  if (!(o.shaft_radius_factor > 1)) throw TemplateError("labels: shaft_radius_factor must exceed 1");
  if (!(o.strip_half_width > 0) || !(o.marker_spacing > 0))
    throw TemplateError("labels: strip_half_width and marker_spacing must be positive");
}

TemplateLabels find_labels(const TriangleMesh& surface, const LabelOptions& options) {
  validate(options);
  if (surface.vertices.size() < 20 || surface.triangles.empty()) throw TemplateError("labels: mesh is too small");
  const std::vector<Vec3>& x = surface.vertices;
  const std::size_t n = x.size();

  // 1. Long axis, and which end is the blade: the end whose slices spread wider.
  Line axis = fit_line(x);
  AxisCoordinates c = axis_coordinates(x, axis);
  double length = c.s_max - c.s_min;
  const double end_part = 0.1 * length;
  if (max_radius(c, c.s_min, c.s_min + end_part) > max_radius(c, c.s_max - end_part, c.s_max + 1)) {
    axis.direction = -axis.direction;
    c = axis_coordinates(x, axis);
  }

  // 2. Refit the axis to the part that is surely shaft; the blade tilts the first fit.
  std::vector<Vec3> core;
  for (std::size_t i = 0; i < n; ++i)
    if (c.s[i] > c.s_min + 0.05 * length && c.s[i] < c.s_min + 0.6 * length) core.push_back(x[i]);
  if (core.size() < 10) throw TemplateError("labels: too few vertices along the shaft");
  const Vec3 first_direction = axis.direction;
  axis = fit_line(core);
  if (axis.direction.dot(first_direction) < 0) axis.direction = -axis.direction;
  c = axis_coordinates(x, axis);
  length = c.s_max - c.s_min;

  // 3. The shaft ends at the first slice from the butt that is much wider than the shaft's
  // typical slice.
  const double edge = mean_edge_length(surface);
  const double bin = std::max(2 * edge, length / 500);
  const auto bins = static_cast<int>(std::ceil(length / bin));
  std::vector<double> radius(bins);
  for (int b = 0; b < bins; ++b) radius[b] = max_radius(c, c.s_min + b * bin, c.s_min + (b + 1) * bin);
  std::vector<double> core_radii;
  for (int b = 0; b < bins; ++b)
    if ((b + 0.5) * bin > 0.05 * length && (b + 0.5) * bin < 0.6 * length) core_radii.push_back(radius[b]);
  std::nth_element(core_radii.begin(), core_radii.begin() + core_radii.size() / 2, core_radii.end());
  const double shaft_radius = core_radii[core_radii.size() / 2];
  int end_bin = bins;
  for (int b = static_cast<int>(0.6 * bins); b < bins; ++b)
    if (radius[b] > options.shaft_radius_factor * shaft_radius) {
      end_bin = b;
      break;
    }
  if (end_bin == bins) throw TemplateError("labels: found no blade: the mesh is as narrow at both ends as along its shaft");
  const double s_end = c.s_min + end_bin * bin;

  TemplateLabels labels;
  labels.axis_direction = axis.direction;
  labels.butt_end = axis.point + c.s_min * axis.direction;
  labels.shaft_length = s_end - c.s_min;
  Vec3 blade_offset = Vec3::Zero();
  double farthest = std::numeric_limits<double>::lowest();
  for (std::size_t i = 0; i < n; ++i) {
    const auto v = static_cast<std::int32_t>(i);
    if (c.s[i] < s_end) {
      labels.shaft_vertices.push_back(v);
    } else {
      labels.blade_vertices.push_back(v);
      blade_offset += c.offset[i];
    }
    if (c.s[i] > farthest) {
      farthest = c.s[i];
      labels.blade_end = x[i];
    }
  }

  // 4. The stick plane holds the axis and the blade's mean offset from it.
  blade_offset /= static_cast<double>(labels.blade_vertices.size());
  if (blade_offset.norm() < shaft_radius)
    throw TemplateError("labels: the blade does not leave the shaft axis: cannot find the stick plane");
  labels.blade_direction = blade_offset.normalized();
  labels.plane_normal = labels.axis_direction.cross(labels.blade_direction).normalized();
  labels.constraint_normal = options.constraint_side * labels.plane_normal;

  // 5. Constraint line and strip: shaft vertices on the chosen side face, near its centre line
  // (where the in-plane offset from the axis is zero).
  const std::vector<Vec3> normals = vertex_normals(surface);
  const double face_cos = std::cos(35.0 * std::numbers::pi / 180);
  struct FaceVertex {
    std::int32_t index;
    double s;
    double across;  // in-plane offset from the centre line
  };
  std::vector<FaceVertex> face;
  for (std::int32_t v : labels.shaft_vertices)
    if (normals[v].dot(labels.constraint_normal) > face_cos)
      face.push_back({v, c.s[v], c.offset[v].dot(labels.blade_direction)});
  for (const FaceVertex& f : face)
    if (std::abs(f.across) <= options.strip_half_width) labels.constraint_strip.push_back(f.index);
  // One vertex per edge-length step: the one nearest the centre line.
  const auto steps = static_cast<int>(std::ceil(labels.shaft_length / edge));
  std::vector<const FaceVertex*> best(steps, nullptr);
  for (const FaceVertex& f : face) {
    const int k = std::clamp(static_cast<int>((f.s - c.s_min) / edge), 0, steps - 1);
    if (std::abs(f.across) <= options.strip_half_width && (!best[k] || std::abs(f.across) < std::abs(best[k]->across)))
      best[k] = &f;
  }
  for (const FaceVertex* f : best)
    if (f) {
      labels.constraint_line.push_back(f->index);
      labels.constraint_line_offsets.push_back(c.offset[f->index].dot(labels.constraint_normal));
    }
  if (labels.constraint_line.size() < 10)
    throw TemplateError("labels: found only " + std::to_string(labels.constraint_line.size()) +
                        " vertices for the constraint line on the shaft's side face");
  double offset_sum = 0;
  for (double o : labels.constraint_line_offsets) offset_sum += o;
  labels.constraint_offset = offset_sum / static_cast<double>(labels.constraint_line_offsets.size());

  // 6. Marker frames: `origin` and `along` on the constraint face near its centre line, `side`
  // on the in-plane edge that faces the blade.
  const auto nearest = [&](auto&& candidates, auto&& distance) {
    std::int32_t best_index = -1;
    double best_distance = std::numeric_limits<double>::max();
    for (std::int32_t v : candidates)
      if (const double d = distance(v); d < best_distance) {
        best_distance = d;
        best_index = v;
      }
    return best_index;
  };
  std::vector<std::int32_t> edge_face;
  for (std::int32_t v : labels.shaft_vertices)
    if (normals[v].dot(labels.blade_direction) > face_cos) edge_face.push_back(v);
  for (std::size_t k = 0; k < options.marker_fractions.size(); ++k) {
    MarkerFrame m;
    m.name = std::string(1, static_cast<char>('A' + k));
    m.fraction = options.marker_fractions[k];
    const double s = c.s_min + m.fraction * labels.shaft_length;
    if (s + options.marker_spacing > s_end)
      throw TemplateError("labels: marker " + m.name + " at fraction " + std::to_string(m.fraction) +
                          " leaves no room for its frame before the shaft ends");
    const auto on_face_near = [&](double target_s, double target_across) {
      return nearest(labels.constraint_strip, [&](std::int32_t v) {
        return std::pow(c.s[v] - target_s, 2) + std::pow(c.offset[v].dot(labels.blade_direction) - target_across, 2);
      });
    };
    m.vertices[0] = on_face_near(s, 0);
    if (m.vertices[0] < 0) throw TemplateError("labels: no constraint face vertex for marker frame " + m.name);
    // Parallel to the axis from the first, so the frame's first axis follows the shaft.
    m.vertices[1] = on_face_near(s + options.marker_spacing, c.offset[m.vertices[0]].dot(labels.blade_direction));
    m.vertices[2] = nearest(edge_face, [&](std::int32_t v) {
      return std::pow(c.s[v] - s, 2) + std::pow(c.offset[v].dot(labels.plane_normal), 2);
    });
    if (m.vertices[2] < 0 || m.vertices[0] == m.vertices[1])
      throw TemplateError("labels: cannot place marker frame " + m.name + " (mesh too coarse?)");
    labels.markers.push_back(m);
  }
  return labels;
}

Eigen::Matrix3d marker_frame_rotation(const MarkerFrame& frame, const std::vector<Vec3>& positions) {
  const Vec3& o = positions.at(frame.vertices[0]);
  const Vec3 along = (positions.at(frame.vertices[1]) - o).normalized();
  const Vec3 to_side = positions.at(frame.vertices[2]) - o;
  const Vec3 side = (to_side - to_side.dot(along) * along).normalized();
  Eigen::Matrix3d r;
  r.col(0) = along;
  r.col(1) = side;
  r.col(2) = along.cross(side);
  return r;
}

double bend_angle(const Eigen::Matrix3d& rest_a, const Eigen::Matrix3d& rest_b, const Eigen::Matrix3d& a,
                  const Eigen::Matrix3d& b) {
  // B's orientation relative to A, now against at rest: a rotation in A's local frame. Its
  // swing part (what turns A's local shaft axis x) is the bend; the twist about x is left out.
  const Eigen::Matrix3d change = (a.transpose() * b) * (rest_a.transpose() * rest_b).transpose();
  const Vec3 x = Vec3::UnitX();
  const Vec3 turned = change * x;
  // atan2 stays accurate for small angles, where acos of a dot product does not.
  return std::atan2(x.cross(turned).norm(), x.dot(turned));
}

namespace {

nlohmann::json vec(const Vec3& v) { return {v.x(), v.y(), v.z()}; }

const nlohmann::json& field(const nlohmann::json& j, const char* name) {
  if (!j.is_object() || !j.contains(name)) throw TemplateError(std::string("labels: missing \"") + name + "\"");
  return j.at(name);
}

Vec3 read_vec(const nlohmann::json& j, const char* name) {
  const nlohmann::json& a = field(j, name);
  if (!a.is_array() || a.size() != 3 || !a[0].is_number() || !a[1].is_number() || !a[2].is_number())
    throw TemplateError(std::string("labels: \"") + name + "\" must be three numbers");
  return {a[0].get<double>(), a[1].get<double>(), a[2].get<double>()};
}

template <typename T>
std::vector<T> read_list(const nlohmann::json& j, const char* name) {
  try {
    return field(j, name).get<std::vector<T>>();
  } catch (const nlohmann::json::exception&) {
    throw TemplateError(std::string("labels: \"") + name + "\" must be a list of numbers");
  }
}

double read_number(const nlohmann::json& j, const char* name) {
  const nlohmann::json& v = field(j, name);
  if (!v.is_number()) throw TemplateError(std::string("labels: \"") + name + "\" must be a number");
  return v.get<double>();
}

}  // namespace

nlohmann::json to_json(const TemplateLabels& l) {
  nlohmann::json markers = nlohmann::json::array();
  for (const MarkerFrame& m : l.markers)
    markers.push_back({{"name", m.name}, {"fraction", m.fraction}, {"vertices", m.vertices}});
  return {{"axis_direction", vec(l.axis_direction)},
          {"shaft_length", l.shaft_length},
          {"blade_direction", vec(l.blade_direction)},
          {"plane_normal", vec(l.plane_normal)},
          {"butt_end", vec(l.butt_end)},
          {"blade_end", vec(l.blade_end)},
          {"shaft_vertices", l.shaft_vertices},
          {"blade_vertices", l.blade_vertices},
          {"constraint",
           {{"normal", vec(l.constraint_normal)},
            {"line", l.constraint_line},
            {"line_offsets", l.constraint_line_offsets},
            {"offset", l.constraint_offset},
            {"strip", l.constraint_strip}}},
          {"markers", markers}};
}

TemplateLabels labels_from_json(const nlohmann::json& j) {
  TemplateLabels l;
  l.axis_direction = read_vec(j, "axis_direction");
  l.shaft_length = read_number(j, "shaft_length");
  l.blade_direction = read_vec(j, "blade_direction");
  l.plane_normal = read_vec(j, "plane_normal");
  l.butt_end = read_vec(j, "butt_end");
  l.blade_end = read_vec(j, "blade_end");
  l.shaft_vertices = read_list<std::int32_t>(j, "shaft_vertices");
  l.blade_vertices = read_list<std::int32_t>(j, "blade_vertices");
  const nlohmann::json& con = field(j, "constraint");
  l.constraint_normal = read_vec(con, "normal");
  l.constraint_line = read_list<std::int32_t>(con, "line");
  l.constraint_line_offsets = read_list<double>(con, "line_offsets");
  l.constraint_offset = read_number(con, "offset");
  l.constraint_strip = read_list<std::int32_t>(con, "strip");
  if (l.constraint_line_offsets.size() != l.constraint_line.size())
    throw TemplateError("labels: constraint line and its offsets differ in length");
  const nlohmann::json& markers = field(j, "markers");
  if (!markers.is_array()) throw TemplateError("labels: \"markers\" must be a list");
  for (const nlohmann::json& mj : markers) {
    MarkerFrame m;
    const nlohmann::json& name = field(mj, "name");
    if (!name.is_string()) throw TemplateError("labels: a marker's \"name\" must be a string");
    m.name = name.get<std::string>();
    m.fraction = read_number(mj, "fraction");
    const auto v = read_list<std::int32_t>(mj, "vertices");
    if (v.size() != 3) throw TemplateError("labels: marker " + m.name + " needs three vertices");
    std::copy(v.begin(), v.end(), m.vertices.begin());
    l.markers.push_back(m);
  }
  return l;
}

}  // namespace sb
