// Labels found from the geometry alone, so that they work for imported meshes too: the long
// axis, butt and blade ends, shaft and blade vertices, a constraint line and strip on one side
// face of the shaft, and the marker frames A, B, C used for bend angles.
#pragma once

#include "geometry/types.h"

#include <nlohmann/json_fwd.hpp>

#include <array>
#include <string>
#include <vector>

namespace sb {

struct LabelOptions {
  // Marker frame positions as fractions of the shaft length from the butt, A high to C low.
  std::vector<double> marker_fractions = {0.25, 0.55, 0.85};
  // A slice is still shaft while its radius from the axis stays below this times the shaft's
  // typical radius; the hosel bend and the blade exceed it.
  double shaft_radius_factor = 1.3;
  // Which of the two side faces (normals +-plane_normal) carries the constraint line.
  int constraint_side = +1;
  // Side face vertices this close to the face's centre line (m) form the constraint strip.
  double strip_half_width = 0.008;
  // How far along the shaft a marker frame's second vertex sits from its first (m).
  double marker_spacing = 0.06;
};

// Three surface vertices spanning a frame: `origin` and `along` on the constraint face, one
// marker spacing apart along the shaft (on a parallel to the axis); `side` on the in-plane edge
// of the shaft that faces the blade.
struct MarkerFrame {
  std::string name;
  double fraction = 0;
  std::array<std::int32_t, 3> vertices{};  // origin, along, side
};

struct TemplateLabels {
  // The shaft axis: through butt_end, toward the blade.
  Vec3 axis_direction = Vec3::UnitX();
  double shaft_length = 0;          // along the axis, butt end to where the shaft ends
  Vec3 blade_direction = Vec3::UnitY();  // in the stick plane, perpendicular to the axis, toward the blade
  Vec3 plane_normal = Vec3::UnitZ();     // axis_direction x blade_direction
  Vec3 butt_end = Vec3::Zero();     // the axis point level with the butt end
  Vec3 blade_end = Vec3::Zero();    // the surface point farthest along the axis (the toe)
  std::vector<std::int32_t> shaft_vertices;
  std::vector<std::int32_t> blade_vertices;  // every vertex that is not shaft
  // Constraint line: one vertex per axial step near the centre line of the side face whose
  // outward normal is constraint_normal, ordered butt to hosel; offsets are their distances
  // from the axis along constraint_normal (m).
  Vec3 constraint_normal = Vec3::UnitZ();
  std::vector<std::int32_t> constraint_line;
  std::vector<double> constraint_line_offsets;
  double constraint_offset = 0;  // mean of constraint_line_offsets
  std::vector<std::int32_t> constraint_strip;  // face vertices within strip_half_width of the centre line
  std::vector<MarkerFrame> markers;
};

// Throws TemplateError for options that make no sense.
void validate(const LabelOptions& options);

// Throws TemplateError when the mesh does not look like a stick (no distinct shaft and blade)
// or the options make no sense.
TemplateLabels find_labels(const TriangleMesh& surface, const LabelOptions& options = {});

// A marker frame's orientation from (possibly deformed) positions: columns are the shaft
// direction (origin to along), the in-plane direction toward `side`, and their cross product.
Eigen::Matrix3d marker_frame_rotation(const MarkerFrame& frame, const std::vector<Vec3>& positions);

// Bend angle between frames A and B (radians): how far B has turned relative to A since the
// rest shape, about any axis across the shaft (swing); twist about the shaft does not count.
// Relative to the rest shape, so the frames' own misalignment (they sit on mesh vertices)
// cancels.
double bend_angle(const Eigen::Matrix3d& rest_a, const Eigen::Matrix3d& rest_b, const Eigen::Matrix3d& a,
                  const Eigen::Matrix3d& b);

nlohmann::json to_json(const TemplateLabels& labels);
// Throws TemplateError naming the missing or malformed field.
TemplateLabels labels_from_json(const nlohmann::json& json);

}  // namespace sb
