// RANSAC scoring of 3D quadratic curves x(u) = a + b u + c u^2: one invocation per hypothesis
// fits its 6 sampled points by least squares (3x3 normal equations, solved by the adjugate so
// no division is needed) and counts the points within the inlier distance, testing
// |det * x_j - (a' + b' u_j + c' u_j^2)|^2 < tol^2 det^2 with a' = det * a etc. Only +, -, *
// (correctly rounded in Vulkan) marked `precise`, so sb::CpuCurveRansac, compiled without
// FMA contraction, gets the same counts bit for bit.
#ifndef SB_CURVE_RANSAC_H
#define SB_CURVE_RANSAC_H
#include "interface.h"

SB_CONSTANT(CURVE_SCORE_BINDING_POINTS, 0)   // vec4 (u, x, y, z) per medial point, centred
SB_CONSTANT(CURVE_SCORE_BINDING_SAMPLES, 1)  // uint[CURVE_SAMPLE_SIZE * hypotheses]
SB_CONSTANT(CURVE_SCORE_BINDING_SCORES, 2)   // uint inlier count per hypothesis (0: degenerate)
SB_CONSTANT(CURVE_SAMPLE_SIZE, 6)

SB_PUSH_CONSTANTS_BEGIN(CurveScorePush)
  uint point_count;
  uint hypotheses;
  float tolerance_squared;  // inlier distance^2 (m^2)
  float min_determinant;    // smaller: degenerate sample, score 0
SB_PUSH_CONSTANTS_END(CurveScorePush)

#endif
