// Where each template vertex sits relative to the shaft axis, carried by a deformed shape. A
// cloud point on the stick is moved onto the axis by the offset of its closest surface point,
// and the constraint line is pulled onto the fitted curve by the same offsets: both need the
// offset turned with the shaft's local rotation, which on a bent stick differs along the shaft.
#pragma once

#include <Eigen/Core>

#include <cstddef>
#include <vector>

#include "fem_gpu/stick_constraints.h"
#include "geometry/types.h"
#include "pipeline/shaft_curve.h"
#include "reconstruction/medial_axis.h"
#include "reconstruction/surface_correspondence.h"
#include "stick_template/stick_template.h"

namespace sb {

struct AxialFrame {
  std::vector<double> s;           // per vertex: position along the rest shaft axis (m from the butt)
  std::vector<Vec3> rest_offset;   // per vertex: from the rest axis point at s to the vertex (template frame)
};

AxialFrame axial_frame(const StickTemplate& stick);

// Per vertex, the rotation of the material around it: the polar rotation of the volume-weighted
// sum of its tets' deformation gradients (rest -> `positions`).
std::vector<Eigen::Matrix3d> vertex_rotations(const TetMesh& rest, const std::vector<Vec3>& positions);

// Per vertex, the shaft's local rotation without twist: the rigid rotation of `roll_vertices`
// (the blade's), then the smallest turn that takes its axis direction onto the local axis
// direction of `positions`. Offsets turned by the full local rotation let a twist of the shaft
// feed on itself from frame to frame (the curve fit cannot see a roll of a nearly round
// section); the blade is what sets the roll. Not the whole stick's fit: on a bent stick the
// blade, off the axis, turns part of the bend into that fit's roll (32 degrees at a slap
// shot's peak, where the blade's own fit is within 0.4 of every ring's; README "Why the peak
// A-B angle read low").
std::vector<Eigen::Matrix3d> swing_rotations(const TetMesh& rest, const std::vector<Vec3>& positions,
                                             const Vec3& axis_direction, const std::vector<std::int32_t>& roll_vertices);

// Per vertex, the offset from the deformed axis: rotation * rest_offset.
std::vector<Vec3> deformed_offsets(const AxialFrame& frame, const std::vector<Eigen::Matrix3d>& rotations);

// The share of the line's axial length the curve must span for the line above it to go free.
inline constexpr double kButtFreeCurveShare = 0.6;

// The bend step's targets: each constraint-line vertex onto `curve` at its axial position, plus
// its offset (`offsets` from deformed_offsets), so the line lands where it sits on the bent
// shaft; where the curve spans kButtFreeCurveShare of the line, only those from its butt-most
// slice on (axial position >= s_min). Each of `blade_vertices` held where `positions` has it,
// so the shape cannot roll about the line.
fem::StickTargets stick_targets(const ShaftCurve& curve, const AxialFrame& frame, const std::vector<Vec3>& offsets,
                                const std::vector<std::int32_t>& line_vertices,
                                const std::vector<std::int32_t>& blade_vertices, const std::vector<Vec3>& positions);

// The blade vertices the bend step holds: those not on the constraint line.
std::vector<std::int32_t> blade_constraint_vertices(const TemplateLabels& labels, std::size_t vertex_count);

}  // namespace sb
