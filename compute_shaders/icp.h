// Rigid point-to-plane ICP on the device (sb::GpuIcp; sb::CpuIcp is the reference), every
// iteration in one submission. Per iteration, icp.comp finds each cloud point's closest surface
// point (surface_search.glsl), forms its terms of the 6x6 normal equations (Tukey weights) and
// sums its workgroup's terms in a fixed tree order; icp_update.comp, one workgroup, sums the
// workgroups' partial sums in a fixed order, solves the system in double (LDL^T), moves the
// pose and tests convergence. Once the state says converged or failed, later iterations leave
// it as it is, so the host records the iteration cap and reads the state once.
#ifndef SB_ICP_H
#define SB_ICP_H
#include "surface_search.h"

SB_CONSTANT(ICP_WORKGROUP, 64)  // both kernels; a power of two (tree reduction)

SB_CONSTANT(ICP_BINDING_POINTS, 0)          // dvec4 per cloud point, camera frame
SB_CONSTANT(ICP_BINDING_VERTICES, 1)        // the surface, as in surface_correspondence.h
SB_CONSTANT(ICP_BINDING_TRIANGLES, 2)
SB_CONSTANT(ICP_BINDING_RING_OFFSETS, 3)
SB_CONSTANT(ICP_BINDING_RING_TRIANGLES, 4)
SB_CONSTANT(ICP_BINDING_STATE, 5)           // double[ICP_STATE_DOUBLES]
SB_CONSTANT(ICP_BINDING_PARTIALS, 6)        // double[ICP_TERMS] per workgroup of icp.comp

// The terms summed over points: JtJ's upper triangle (21, row by row), Jtr (6), the Tukey
// weights, the inliers and their squared distances. In ICP_MODE_CENTRE: the template-frame
// points' x, y, z and their count.
SB_CONSTANT(ICP_TERMS, 30)
SB_CONSTANT(ICP_TERM_JTR, 21)
SB_CONSTANT(ICP_TERM_WEIGHT, 27)
SB_CONSTANT(ICP_TERM_INLIERS, 28)
SB_CONSTANT(ICP_TERM_INLIER_SQUARED, 29)

// The state, all doubles: the pose first, laid out as surface_correspondence.h's POSE_DOUBLES.
SB_CONSTANT(ICP_STATE_POSE, 0)
SB_CONSTANT(ICP_STATE_CENTRE, 12)             // 3: the rotation centre, template frame
SB_CONSTANT(ICP_STATE_SUMS, 15)               // ICP_TERMS: the last sums
SB_CONSTANT(ICP_STATE_ITERATIONS, 45)
SB_CONSTANT(ICP_STATE_STATUS, 46)             // ICP_RUNNING, ...
SB_CONSTANT(ICP_STATE_MAX_DISTANCE, 47)       // options, set by the host
SB_CONSTANT(ICP_STATE_TRANSLATION_TOLERANCE, 48)
SB_CONSTANT(ICP_STATE_ROTATION_TOLERANCE, 49)
SB_CONSTANT(ICP_STATE_DOUBLES, 50)

SB_CONSTANT(ICP_RUNNING, 0)
SB_CONSTANT(ICP_CONVERGED, 1)
SB_CONSTANT(ICP_FAILED_FEW_INLIERS, 2)   // fewer than 6 correspondences within the cut-off
SB_CONSTANT(ICP_FAILED_DEGENERATE, 3)    // the normal equations are not positive definite

SB_CONSTANT(ICP_MODE_CENTRE, 0)   // sum the points (the rotation centre)
SB_CONSTANT(ICP_MODE_ITERATE, 1)  // one iteration
SB_CONSTANT(ICP_MODE_FINAL, 2)    // the sums at the final pose (fitness, RMSE)

SB_PUSH_CONSTANTS_BEGIN(IcpPush)
  uint point_count;
  uint vertex_count;
  uint group_count;  // workgroups of icp.comp: partial sums for icp_update.comp
  uint mode;
SB_PUSH_CONSTANTS_END(IcpPush)

#endif
