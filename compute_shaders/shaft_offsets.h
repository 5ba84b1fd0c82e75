// The shaft offsets of a shape that lies on the device (sb::GpuShaftOffsets; the reference is
// sb::swing_rotations, then sb::deformed_offsets, pipeline/shaft_offsets.h), for the stage that
// follows the bend step in its submission (the next pass's pruning and medial axis):
//   SHAFT_MODE_RIGID, one workgroup: fit_rigid of the roll vertices (the blade's) from the rest
//     mesh onto the shape (the means, then the cross-covariance about them, each summed in a
//     fixed order; Newton's polar factor).
//   SHAFT_MODE_OFFSETS, an invocation per surface vertex: the volume-weighted sum of its tets'
//     deformation gradients (its tets in index order, the order the reference adds them in),
//     their polar factor, the swing from the rigid axis onto its axis after the rigid rotation,
//     and its rest offset turned by that: (offset, axial s), the layout GpuMedialAxis reads.
//   SHAFT_MODE_LINE: the constraint line's vertices' offsets, which the host's bend targets need.
// A polar factor that does not settle (where the reference takes the SVD) or a swing of nearly
// half a turn is counted in STATUS: the host then makes the offsets itself.
#ifndef SB_SHAFT_OFFSETS_H
#define SB_SHAFT_OFFSETS_H
#include "interface.h"

SB_CONSTANT(SHAFT_WORKGROUP, 64)  // a power of two (the rigid fit's tree)

SB_CONSTANT(SHAFT_BINDING_POSITIONS, 0)     // dvec4 per vertex: the shape (surface vertices first)
SB_CONSTANT(SHAFT_BINDING_REST, 1)          // dvec4 per vertex: the rest shape
SB_CONSTANT(SHAFT_BINDING_TETS, 2)          // ivec4 per tet
SB_CONSTANT(SHAFT_BINDING_TET_INVERSE, 3)   // 3 dvec4 per tet: Dm^-1's columns, w of the first: |det Dm| / 6
SB_CONSTANT(SHAFT_BINDING_VERTEX_TETS, 4)   // uint: offsets [surface + 1], then each vertex's tets ascending
SB_CONSTANT(SHAFT_BINDING_FRAME, 5)         // dvec4 per surface vertex: rest offset, axial s
SB_CONSTANT(SHAFT_BINDING_PARAMETERS, 6)    // double: the axis direction (3), then the rigid rotation (9, row-major)
SB_CONSTANT(SHAFT_BINDING_OFFSETS, 7)       // dvec4 per surface vertex: offset, axial s
SB_CONSTANT(SHAFT_BINDING_LINE, 8)          // uint per constraint-line vertex
SB_CONSTANT(SHAFT_BINDING_LINE_OFFSETS, 9)  // dvec4 per constraint-line vertex: its offset, 0
SB_CONSTANT(SHAFT_BINDING_STATUS, 10)       // uint: polar factors or swings left to the host
SB_CONSTANT(SHAFT_BINDING_ROLL, 11)         // uint per roll vertex (the rigid fit's)
SB_CONSTANT(SHAFT_BINDING_COUNT, 12)

SB_CONSTANT(SHAFT_PARAMETER_AXIS, 0)
SB_CONSTANT(SHAFT_PARAMETER_RIGID, 3)
SB_CONSTANT(SHAFT_PARAMETER_DOUBLES, 12)

SB_CONSTANT(SHAFT_MODE_RIGID, 0)    // one workgroup
SB_CONSTANT(SHAFT_MODE_OFFSETS, 1)  // an invocation per surface vertex
SB_CONSTANT(SHAFT_MODE_LINE, 2)     // an invocation per constraint-line vertex: its offset

SB_PUSH_CONSTANTS_BEGIN(ShaftOffsetsPush)
  uint vertex_count;   // of the rest mesh
  uint surface_count;  // its first vertices: the surface's
  uint line_count;
  uint mode;
  uint roll_count;     // the rigid fit's vertices
  uint pad0, pad1, pad2;
SB_PUSH_CONSTANTS_END(ShaftOffsetsPush)

#endif
