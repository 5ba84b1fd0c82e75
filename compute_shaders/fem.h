// The bend step's co-rotational FEM on the GPU (sb::fem::GpuCorotationalSolver): bindings, the
// solve's state and the push constants shared by every fem_*.comp kernel. Every fem pipeline
// takes the same FEM_BUFFER_COUNT buffers in this order, so one binding list serves all. Vectors
// are one vec4 per vertex (w unused), matrices 3 vec4 columns.
#ifndef SB_FEM_H
#define SB_FEM_H
#include "interface.h"

SB_CONSTANT(FEM_BINDING_TET_VERTICES, 0)   // ivec4 per tet
SB_CONSTANT(FEM_BINDING_TET_REST, 1)       // 3 vec4 per tet: (g1, volume), (g2, 0), (g3, 0); g0 = -g1-g2-g3
SB_CONSTANT(FEM_BINDING_TET_ROTATION, 2)   // 4 vec4 per tet: quaternion (x, y, z, w), then R's columns
SB_CONSTANT(FEM_BINDING_CORNER_FORCE, 3)   // vec4 per tet corner (4 per tet), written by fem_tet_forces
SB_CONSTANT(FEM_BINDING_VERTEX_OFFSETS, 4) // uint[n + 1]: CSR offsets into the corner list
SB_CONSTANT(FEM_BINDING_VERTEX_CORNERS, 5) // uint 4 * tet + corner, per vertex in fixed order
SB_CONSTANT(FEM_BINDING_CONSTRAINT, 6)     // 4 vec4 per vertex: W's columns, then W (t - x_ref) + f
SB_CONSTANT(FEM_BINDING_PRECONDITIONER, 7) // 3 vec4 per vertex: the inverse diagonal block's columns
// Positions are x = x_ref + u, x_ref the solve's warm start: the iterations move u only, which
// stays the size of a frame's change, so float resolves x far below its own rounding of x_ref.
SB_CONSTANT(FEM_BINDING_X_REF, 8)          // reference positions
SB_CONSTANT(FEM_BINDING_U, 9)              // correction, what the iterations update
SB_CONSTANT(FEM_BINDING_R, 10)             // residual b - K(R) x
SB_CONSTANT(FEM_BINDING_P, 11)             // search direction
SB_CONSTANT(FEM_BINDING_STATE, 12)         // FemState: the scalars of the solve
SB_CONSTANT(FEM_BINDING_Z, 13)             // preconditioned residual z = M^-1 r (the new r parked there first)
// The coarse level of PCG's two-level preconditioner M^-1 = D^-1 + Z C^-1 Z^T, Z the rigid modes
// (3 translations, 3 rotations) of m vertex aggregates, C = Z^T K Z (GpuCorotationalSolver):
SB_CONSTANT(FEM_BINDING_COARSE_MAP, 14)    // uint: aggregate offsets [m + 1], members [n], aggregate of each vertex [n]
SB_CONSTANT(FEM_BINDING_COARSE_BASIS, 15)  // vec4 per vertex: its position minus its aggregate's centre
SB_CONSTANT(FEM_BINDING_COARSE_INVERSE, 16) // C^-1 as (2m)^2 4x4 blocks (row block-major), 4 vec4 columns each
SB_CONSTANT(FEM_BINDING_COARSE_VECTOR, 17) // vec4 [2m] Z^T r (per aggregate: force, torque), then [2m] C^-1 Z^T r
SB_CONSTANT(FEM_BINDING_PARTIALS, 18)      // vec4 per vertex workgroup: its sums (xyz) and maximum (w)
// Per aggregate, 3 vec4 (columns): its rotation Q_a since C was factored. C^-1 is used in the
// aggregates' frames of that moment: y = Q C^-1 Q^T (Z^T r) (GpuSolveOptions::coarse_refactor_deg).
SB_CONSTANT(FEM_BINDING_COARSE_ROTATION, 19)
SB_CONSTANT(FEM_BUFFER_COUNT, 20)

// FEM_BINDING_STATE, 16 uints (the floats stored as their bits). The host zeroes it at the
// start of a solve; fem_reduce writes it; every other kernel returns at once when done != 0.
SB_CONSTANT(FEM_STATE_DONE, 0)            // FEM_DONE_*
SB_CONSTANT(FEM_STATE_ITERATIONS, 1)      // PCG iterations done
SB_CONSTANT(FEM_STATE_SMALL_STEPS, 2)     // consecutive iterations that moved no vertex more than pc.stop_step
SB_CONSTANT(FEM_STATE_RZ, 3)              // float r.z of the current residual
SB_CONSTANT(FEM_STATE_RR, 4)              // float |r|^2 of the current residual
SB_CONSTANT(FEM_STATE_BETA, 5)            // float Polak-Ribiere+ beta for the next direction
SB_CONSTANT(FEM_STATE_ALPHA, 6)           // float the step along p
SB_CONSTANT(FEM_STATE_INITIAL_RR, 7)      // float |r|^2 at the warm start
SB_CONSTANT(FEM_STATE_WORDS, 16)

SB_CONSTANT(FEM_DONE_NOT, 0)
SB_CONSTANT(FEM_DONE_RESIDUAL, 1)         // |r|^2 below pc.stop_residual_sq
SB_CONSTANT(FEM_DONE_STALLED, 2)          // pc.stall_iterations steps under pc.stop_step
SB_CONSTANT(FEM_DONE_LIMIT, 3)            // pc.max_iterations reached
SB_CONSTANT(FEM_DONE_DIVERGED, 4)         // a non-finite or non-positive r.z

// What a dispatch of fem_vertex, fem_tet_forces, fem_coarse or fem_reduce does (pc.stage).
SB_CONSTANT(FEM_STAGE_RESIDUAL, 0)        // vertex: r_new = b - K x parked in z; tet: corner forces of x (rotations refreshed)
SB_CONSTANT(FEM_STAGE_PRECONDITION, 1)    // vertex: z = M^-1 r_new, partials (r.z, r.r, r_old.z); reduce: stop tests, beta
SB_CONSTANT(FEM_STAGE_DIRECTION, 2)       // vertex: p = z + beta p; tet: corner forces of p
SB_CONSTANT(FEM_STAGE_CURVATURE, 3)       // vertex: partials (p.K p, r.p, max |p|); reduce: alpha, step test
SB_CONSTANT(FEM_STAGE_UPDATE, 4)          // vertex: u += alpha p
SB_CONSTANT(FEM_STAGE_COARSE_RESTRICT, 5) // coarse: Q^T Z^T r_new per aggregate
SB_CONSTANT(FEM_STAGE_COARSE_SOLVE, 6)    // coarse: C^-1 (Q^T Z^T r_new) per row block

// fem_positions.comp (FemPush's vertex_count): x_ref + u as dvec4 per vertex (w 0), into a
// buffer of the stage that follows the solve on the device.
SB_CONSTANT(FEM_POSITIONS_BINDING_X_REF, 0)
SB_CONSTANT(FEM_POSITIONS_BINDING_U, 1)
SB_CONSTANT(FEM_POSITIONS_BINDING_SOLVED, 2)
SB_CONSTANT(FEM_POSITIONS_BUFFER_COUNT, 3)

SB_PUSH_CONSTANTS_BEGIN(FemPush)
  uint tet_count;
  uint vertex_count;
  uint stage;                  // FEM_STAGE_*
  uint max_iterations;         // PCG iterations in all; the solve is done after this many
  uint rotation_iterations;    // most Mueller et al. 2016 steps per rotation refresh
  uint reset_rotations;        // 1: start the rotation iteration from pc.start_rotation
  uint refresh_rotations;      // fem_tet_forces (residual stage): 1 refreshes the rotations from x
  uint coarse_aggregates;      // m of the coarse level; 0: block Jacobi alone
  uint partial_count;          // vertex workgroups, each one FEM_BINDING_PARTIALS entry
  float mu;                    // Lame parameters (Pa)
  float lambda;
  float stop_residual_sq;      // done once |r|^2 falls below this
  float max_step;              // most a vertex moves per iteration (m); 0: no limit
  // Done once stall_iterations consecutive iterations each moved no vertex more than stop_step
  // (m): the float residual has a floor, the step test sees it.
  float stop_step;             // 0: off
  uint stall_iterations;
  // The warm start's rigid rotation against the rest shape (unit quaternion x, y, z, w), where
  // each solve's rotations start: a tet's own is then within its bend of it.
  float start_rotation_x;
  float start_rotation_y;
  float start_rotation_z;
  float start_rotation_w;
SB_PUSH_CONSTANTS_END(FemPush)

#endif
