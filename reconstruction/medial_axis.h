// Medial axis of the shaft points, robust to gloves and gaps. Each shaft point p, with the
// normal n of its closest template point and that point's depth h = n . offset above the
// template's own axis, says: the axis lies on the plane n . (p - c) = h (the "inward shift along
// the normal by the half-thickness", right for every face and edge of a 30 x 20 mm section).
// The points are cut into slices along the template axis and each slice's axis point is the
// least-squares point of its planes, outliers trimmed; where the visible faces leave a
// direction unseen (one flat face says nothing about where along it the axis is), a weak pull
// toward p - offset (the template's own answer) decides. Slices with too few points or too
// wide a spread of plane residuals (a glove, a stray blob) are dropped.
#pragma once

#include <string>
#include <vector>

#include "geometry/types.h"
#include "reconstruction/surface_correspondence.h"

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
  double max_slice_spread = 0.004;   // median |plane residual| in the slice (m); above: dropped
  double prior_weight = 0.01;        // pull toward p - offset, relative to one plane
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

// One shaft point as the slicing sees it (camera frame): its axial position s (m from the butt),
// the point, the unit normal of its surface point, the depth of that surface point above the
// axis along the normal, and p - offset (the axis point the template alone would give).
struct MedialSample {
  double s = 0;
  Vec3 point = Vec3::Zero();
  Vec3 normal = Vec3::Zero();
  double depth = 0;
  Vec3 prior = Vec3::Zero();
};

// The slicing on its own; non-finite samples are skipped. The tracker uses it with normals and
// offsets carried by the deformed shape of the previous frame.
MedialAxisResult slice_medial_axis(const std::vector<MedialSample>& samples, double shaft_length,
                                   const MedialAxisOptions& options = {});

// points: camera frame; surface: each point's closest template point (template frame, e.g.
// SurfacePruneResult::surface); pose: template -> camera.
MedialAxisResult compute_medial_axis(const std::vector<Vec3>& points, const std::vector<SurfacePoint>& surface,
                                     const RigidPose& pose, const ShaftAxis& axis, const MedialAxisOptions& options = {});

}  // namespace sb
