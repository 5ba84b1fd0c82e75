// RANSAC of 3D quadratic curves x(u) = a + b u + c u^2 on the device (sb::GpuCurveRansac;
// sb::CpuCurveRansac is the reference). curve_ransac_draw.comp, an invocation a hypothesis,
// draws its CURVE_SAMPLE_SIZE distinct point indices from Philox4x32-10 (philox.glsl): draw j
// of hypothesis h is word j % 4 of the block of counter (h, j / 4, 0, 0) under the key (the
// seed's low and high words), scaled to an index by the high word of word * point_count; an
// index already drawn is drawn again, up to CURVE_MAX_DRAWS draws, and slots still empty then
// take the smallest indices not drawn (sb::draw_curve_sample, the host's, is the same rule).
// curve_ransac.comp: one invocation per hypothesis fits its
// 6 sampled points by least squares (3x3 normal equations, solved by the adjugate so no
// division is needed) and counts the points within the inlier distance, testing
// |det * x_j - (a' + b' u_j + c' u_j^2)|^2 < tol^2 det^2 with a' = det * a etc. Only +, -, *
// (correctly rounded in Vulkan) marked `precise`, so the reference, compiled without FMA
// contraction, gets the same counts bit for bit. Each workgroup then keeps its best hypothesis
// (most inliers, ties to the lowest index) by a uint atomicMax, and curve_ransac_select.comp,
// one workgroup, keeps the best of those in a fixed order and writes it with its sample. That
// order is total, so the winner does not depend on the reduction's order: it is the CPU's.
#ifndef SB_CURVE_RANSAC_H
#define SB_CURVE_RANSAC_H
#include "interface.h"

SB_CONSTANT(CURVE_WORKGROUP, 64)  // both kernels; a power of two (tree reduction)
SB_CONSTANT(CURVE_LANE_BITS, 6)   // log2(CURVE_WORKGROUP): a lane in a key, under the inliers
SB_CONSTANT(CURVE_MAX_POINTS, 1u << 26)  // 32 - CURVE_LANE_BITS bits for an inlier count

SB_CONSTANT(CURVE_BINDING_POINTS, 0)    // vec4 (u, x, y, z) per medial point, centred
SB_CONSTANT(CURVE_BINDING_SAMPLES, 1)   // uint[CURVE_SAMPLE_SIZE * hypotheses]
SB_CONSTANT(CURVE_BINDING_SCORES, 2)    // uint inlier count per hypothesis (0: degenerate)
SB_CONSTANT(CURVE_BINDING_PARTIALS, 3)  // uvec2 (inliers, hypothesis): each workgroup's best
SB_CONSTANT(CURVE_BINDING_RESULT, 4)    // uint[CURVE_RESULT_WORDS]
SB_CONSTANT(CURVE_BINDING_COUNT, 5)     // uint: how many points (uploaded, or made on the device)
SB_CONSTANT(CURVE_BINDINGS, 6)
SB_CONSTANT(CURVE_SAMPLE_SIZE, 6)
SB_CONSTANT(CURVE_MAX_DRAWS, 64)  // per hypothesis: 6 distinct of 6 points needs 15 on average

SB_CONSTANT(CURVE_RESULT_HYPOTHESIS, 0)  // the winner's index
SB_CONSTANT(CURVE_RESULT_INLIERS, 1)     // and its inlier count
SB_CONSTANT(CURVE_RESULT_SAMPLE, 2)      // then its CURVE_SAMPLE_SIZE point indices
SB_CONSTANT(CURVE_RESULT_WORDS, 8)

SB_PUSH_CONSTANTS_BEGIN(CurveRansacPush)
  uint hypotheses;
  float tolerance_squared;  // inlier distance^2 (m^2)
  float min_determinant;    // smaller: degenerate sample, score 0
  uint group_count;         // workgroups of curve_ransac.comp: partials for the selection
  uint seed_low;            // CurveRansacOptions::seed, the Philox key
  uint seed_high;
SB_PUSH_CONSTANTS_END(CurveRansacPush)

#endif
