// Medial axis of the shaft points, robust to gloves and gaps: every shaft point is moved onto
// the axis by the offset of its closest template point from the template's own axis (the
// "inward shift along the normal by the half-thickness", but right for every face and edge of
// a 30 x 20 mm section), the shifted points are cut into slices along the template axis, each
// slice gives its component-wise median, and slices with too few points or too wide a spread
// (a glove, a stray blob) are dropped.
#pragma once

#include <string>
#include <vector>

#include "geometry/types.h"
#include "reconstruction/surface.h"

namespace sb {

// The shaft axis in the template frame (from TemplateLabels: butt_end, axis_direction,
// shaft_length).
struct ShaftAxis {
  Vec3 origin = Vec3::Zero();
  Vec3 direction = Vec3::UnitX();
  double length = 0;
};

struct MedialAxisOptions {
  double slice_length = 0.025;       // m along the axis
  std::size_t min_slice_points = 5;  // fewer: the slice is dropped
  double max_slice_spread = 0.010;   // median distance to the slice median (m); above: dropped
  double start_margin = 0.02;        // ignore the butt cap ...
  double end_margin = 0.05;          // ... and the hosel, where the shaft turns into the blade
  std::size_t min_slices = 6;        // fewer kept slices: the frame fails
};

struct MedialSlice {
  double s = 0;             // slice centre along the axis (m from the origin)
  Vec3 point = Vec3::Zero();  // the slice's median, camera frame
  std::size_t count = 0;
  double spread = 0;
  bool kept = false;
};

struct MedialAxisResult {
  bool ok = false;
  std::string failure;
  std::vector<double> s;       // kept slices: axial position (m) ...
  std::vector<Vec3> points;    // ... and medial point (camera frame)
  std::vector<MedialSlice> slices;  // all slices, kept or not
  std::size_t dropped_slices = 0;
  double wall_ms = 0;
};

// points: camera frame; surface: each point's closest template point (template frame, e.g.
// SurfacePruneResult::surface); pose: template -> camera.
MedialAxisResult compute_medial_axis(const std::vector<Vec3>& points, const std::vector<SurfacePoint>& surface,
                                     const RigidPose& pose, const ShaftAxis& axis, const MedialAxisOptions& options = {});

}  // namespace sb
