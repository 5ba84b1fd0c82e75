// The second pruning's choice and the medial axis on the device (sb::GpuMedialAxis; the
// reference is sb::CpuMedialAxis, reconstruction/medial_axis.h). After surface_correspondence.comp
// has each cloud point's closest point on the shape, in the same submission:
//   medial_sample.comp, an invocation a point: kept (a triangle within max_distance), its
//     plane through the axis (sb::MedialSample) and its slice; the slices' member counts by
//     integer atomics, the same whatever order they run in.
//   medial_slice.comp, a workgroup a slice: its members gathered in point order, the
//     least-squares point of their planes, the residuals' median, the trimmed fit and its
//     spread; every sum strided over the lanes, then a tree: a fixed order, no float atomics.
//     The workgroup after the last slice packs the kept flags into bits for the host.
//   medial_curve_input.comp, where the curve's RANSAC follows in the same submission: the
//     kept slices' points as sb::make_curve_problem centres them (one invocation, the sums in
//     slice order, `precise`: no contraction, so the host's doubles come out the same), and
//     their count, for curve_ransac_draw.comp and the rest (curve_ransac.h).
// What comes back: the bits (a point's index says which host point it is), two dvec4s a
// slice and the curve's winner; the closest points and the samples stay on the device.
#ifndef SB_MEDIAL_AXIS_H
#define SB_MEDIAL_AXIS_H
#include "interface.h"

SB_CONSTANT(MEDIAL_WORKGROUP, 64)

SB_CONSTANT(MEDIAL_BINDING_POINTS, 0)      // dvec4 per cloud point, camera frame
SB_CONSTANT(MEDIAL_BINDING_VERTICES, 1)    // dvec4 per vertex of the shape, camera frame
SB_CONSTANT(MEDIAL_BINDING_TRIANGLES, 2)   // uvec4 per triangle (w unused)
SB_CONSTANT(MEDIAL_BINDING_OFFSETS, 3)     // dvec4 per vertex: offset from the deformed axis; w: axial s
SB_CONSTANT(MEDIAL_BINDING_CLOSEST, 4)     // 2 dvec4 per point (surface_correspondence.h)
SB_CONSTANT(MEDIAL_BINDING_PARAMETERS, 5)  // double[MEDIAL_PARAMETER_COUNT]
SB_CONSTANT(MEDIAL_BINDING_SAMPLES, 6)     // 3 dvec4 per point: (point, s), (normal, depth), (prior, 0)
SB_CONSTANT(MEDIAL_BINDING_SLICE_OF, 7)    // uint per point: its slice, MEDIAL_UNSLICED or MEDIAL_DROPPED
SB_CONSTANT(MEDIAL_BINDING_COUNTS, 8)      // uint per slice, zero before medial_sample.comp
SB_CONSTANT(MEDIAL_BINDING_MEMBERS, 9)     // uint per sliced point: slice by slice, in point order
SB_CONSTANT(MEDIAL_BINDING_RESIDUALS, 10)  // double per sliced point, as the members
SB_CONSTANT(MEDIAL_BINDING_SLICES, 11)     // 2 dvec4 per slice: (point, count), (spread, 0, 0, 0)
SB_CONSTANT(MEDIAL_BINDING_KEPT, 12)       // uint words: bit i % 32 of word i / 32 set where point i is kept
SB_CONSTANT(MEDIAL_BINDING_CURVE_POINTS, 13)  // vec4 (u, x, y, z) per kept slice: the curve's input
SB_CONSTANT(MEDIAL_BINDING_CURVE_COUNT, 14)   // uint: how many
SB_CONSTANT(MEDIAL_BINDING_COUNT, 15)

SB_CONSTANT(MEDIAL_UNSLICED, 0xfffffffeu)  // kept, outside the sliced range (or not finite)
SB_CONSTANT(MEDIAL_DROPPED, 0xffffffffu)   // not kept

// The parameters buffer, doubles as the host has them (push constants hold no doubles).
SB_CONSTANT(MEDIAL_MAX_DISTANCE, 0)   // SurfacePruneOptions::max_distance
SB_CONSTANT(MEDIAL_S0, 1)             // first sliced s: start_margin
SB_CONSTANT(MEDIAL_S1, 2)             // end of the sliced range: shaft length - end_margin
SB_CONSTANT(MEDIAL_SLICE_LENGTH, 3)
SB_CONSTANT(MEDIAL_PRIOR_WEIGHT, 4)
SB_CONSTANT(MEDIAL_MIN_SLICE_POINTS, 5)   // a slice is kept with at least this many points ...
SB_CONSTANT(MEDIAL_MAX_SLICE_SPREAD, 6)   // ... and a spread at most this (sb::keep_slices)
SB_CONSTANT(MEDIAL_CURVE_HALF_LENGTH_MIN, 7)  // make_curve_problem's least half length
SB_CONSTANT(MEDIAL_PARAMETER_COUNT, 8)

SB_PUSH_CONSTANTS_BEGIN(MedialPush)
  uint point_count;
  uint slice_count;
  uint word_count;  // ceil(point_count / 32)
SB_PUSH_CONSTANTS_END(MedialPush)

#endif
