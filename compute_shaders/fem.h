// The bend step's co-rotational FEM on the GPU (sb::fem::GpuCorotationalSolver): bindings and
// push constants shared by fem_rotations.comp, fem_preconditioner.comp and fem_iterate.comp.
// Every fem pipeline takes the same FEM_BUFFER_COUNT buffers in this order, so one binding list
// serves all three. Vectors are one vec4 per vertex (w unused), matrices 3 vec4 columns.
#ifndef SB_FEM_H
#define SB_FEM_H
#include "interface.h"

SB_CONSTANT(FEM_BINDING_TET_VERTICES, 0)   // ivec4 per tet
SB_CONSTANT(FEM_BINDING_TET_REST, 1)       // 3 vec4 per tet: (g1, volume), (g2, 0), (g3, 0); g0 = -g1-g2-g3
SB_CONSTANT(FEM_BINDING_TET_ROTATION, 2)   // 4 vec4 per tet: quaternion (x, y, z, w), then R's columns
SB_CONSTANT(FEM_BINDING_CORNER_FORCE, 3)   // vec4 per tet corner (4 per tet), written by the tet pass
SB_CONSTANT(FEM_BINDING_VERTEX_OFFSETS, 4) // uint[n + 1]: CSR offsets into the corner list
SB_CONSTANT(FEM_BINDING_VERTEX_CORNERS, 5) // uint 4 * tet + corner, per vertex in fixed order
SB_CONSTANT(FEM_BINDING_CONSTRAINT, 6)     // 4 vec4 per vertex: W's columns, then W (t - x_ref) + f
SB_CONSTANT(FEM_BINDING_PRECONDITIONER, 7) // 3 vec4 per vertex: the inverse diagonal block's columns
// Positions are x = x_ref + u: the host keeps the reference and moves u into it between submits
// (in double), so u stays small and float resolves x far below its own rounding of x_ref.
SB_CONSTANT(FEM_BINDING_X_REF, 8)          // reference positions
SB_CONSTANT(FEM_BINDING_U, 9)              // correction, what the iterations update
SB_CONSTANT(FEM_BINDING_R, 10)             // residual b - K(R) x
SB_CONSTANT(FEM_BINDING_P, 11)             // search direction (PCG) or the previous u (Chebyshev)
SB_CONSTANT(FEM_BINDING_STATS, 12)         // float: the carried state, the rounds' stats, the history
SB_CONSTANT(FEM_BINDING_Z, 13)             // preconditioned residual z = M^-1 r
// The coarse level of PCG's two-level preconditioner M^-1 = D^-1 + Z C^-1 Z^T, Z the rigid modes
// (3 translations, 3 rotations) of m vertex aggregates, C = Z^T K Z (GpuCorotationalSolver):
SB_CONSTANT(FEM_BINDING_COARSE_MAP, 14)    // uint: aggregate offsets [m + 1], members [n], aggregate of each vertex [n]
SB_CONSTANT(FEM_BINDING_COARSE_BASIS, 15)  // vec4 per vertex: its position minus its aggregate's centre
SB_CONSTANT(FEM_BINDING_COARSE_INVERSE, 16) // C^-1 as (2m)^2 4x4 blocks (row block-major), 4 vec4 columns each
SB_CONSTANT(FEM_BINDING_COARSE_VECTOR, 17) // vec4 [2m] Z^T r (per aggregate: force, torque), then [2m] C^-1 Z^T r
SB_CONSTANT(FEM_BUFFER_COUNT, 18)

// State carried from one round to the next, at 0: r.z of the last PCG iteration; at 1: the
// number of consecutive PCG iterations so far whose largest vertex move was under pc.stop_step.
SB_CONSTANT(FEM_STAT_CARRIED_RZ, 0)
SB_CONSTANT(FEM_STAT_CARRIED_SMALL_STEPS, 1)
// Per round (one rotation refresh and the linear iterations after it), at 8 * (round + 1):
SB_CONSTANT(FEM_STAT_INITIAL_RESIDUAL_SQ, 0)  // |b - K x|^2 right after the refresh
SB_CONSTANT(FEM_STAT_FINAL_RESIDUAL_SQ, 1)    // |b - K x|^2 at the end
SB_CONSTANT(FEM_STAT_ITERATIONS, 2)           // linear iterations done
SB_CONSTANT(FEM_STAT_STALLED, 3)              // 1: it ended on pc.stall_iterations small steps
SB_CONSTANT(FEM_STATS_PER_ROUND, 8)
// PCG also writes (alpha_j, beta_j) of each iteration at FEM_HISTORY_OFFSET + 2 j (the Lanczos
// coefficients the Chebyshev setup takes its eigenvalue estimates from).

SB_CONSTANT(FEM_METHOD_PCG, 0)
SB_CONSTANT(FEM_METHOD_CHEBYSHEV, 1)

SB_PUSH_CONSTANTS_BEGIN(FemPush)
  uint tet_count;
  uint vertex_count;
  uint method;                 // FEM_METHOD_*
  uint max_iterations;         // linear iterations in this round
  uint round;                  // where this round's stats go
  uint history_offset;         // float index of the (alpha, beta) history; 0: not recorded
  uint rotation_iterations;    // most Mueller et al. 2016 steps per rotation refresh
  uint reset_rotations;        // 1: start the rotation iteration from the identity
  uint continue_direction;     // PCG: 1 keeps the last round's direction (Polak-Ribiere), 0 restarts
  uint rotation_refresh_every; // fem_iterate refreshes the rotations every this many iterations; 0: never
  float mu;                    // Lame parameters (Pa)
  float lambda;
  float stop_residual_sq;      // a round ends once |r|^2 falls below this
  float chebyshev_center;      // (lambda_max + lambda_min) / 2 of D^-1 K
  float chebyshev_half_width;  // (lambda_max - lambda_min) / 2
  uint coarse_aggregates;      // m of the coarse level; 0: block Jacobi alone
  float max_step;              // PCG: most a vertex moves per iteration (m); 0: no limit
  // PCG: the solve ends once stall_iterations consecutive iterations (across rounds) each moved
  // no vertex more than stop_step (m): the float residual has a floor, the step test sees it.
  float stop_step;             // 0: off
  uint stall_iterations;
SB_PUSH_CONSTANTS_END(FemPush)

#endif
