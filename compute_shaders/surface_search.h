// Constants of the closest-surface-point search (surface_search.glsl), shared by the kernels
// that include it and by their CPU references.
#ifndef SB_SURFACE_SEARCH_H
#define SB_SURFACE_SEARCH_H
#include "interface.h"

SB_CONSTANT(CORRESPONDENCE_NEAREST, 4)  // nearest vertices whose one-rings are searched
SB_CONSTANT(CORRESPONDENCE_NO_TRIANGLE, 0x7fffffffu)
SB_CONSTANT(CORRESPONDENCE_NEAR_TIE, 0x80000000u)
// Five times the float rounding of a distance to a point 3 m from the camera (2e-7 m), and far
// below anything the stages downstream resolve.
SB_CONSTANT_FLOAT(CORRESPONDENCE_TIE_M, 1e-6f)
// A pose in a buffer: R row-major (9), then t (3), template -> camera.
SB_CONSTANT(POSE_DOUBLES, 12)

#endif
