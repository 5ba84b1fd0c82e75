// How far each GPU stage may be from its CPU reference on the same input, and why: one table,
// checked by the parity tests (tests/*_gpu_test.cpp) and by `stickbend compare` alike. A value
// is within when |gpu - cpu| <= absolute + relative * |cpu|.
#pragma once

#include <cmath>
#include <string_view>

namespace sb::parity {

struct Tolerance {
  std::string_view name;  // compare's row
  std::string_view unit;
  double absolute = 0;    // in `unit`
  double relative = 0;    // of the CPU value's magnitude
  std::string_view why;

  double bound(double cpu) const { return absolute + relative * std::abs(cpu); }
  bool within(double cpu, double gpu) const { return std::abs(gpu - cpu) <= bound(cpu); }
};

// Integer arithmetic on both sides.
inline constexpr Tolerance kMotionMask{"motion_mask", "pixels", 0, 0, "the same integer function on both: bit for bit"};

// SGM: integer up to the subpixel parabola, whose float division may round otherwise on the
// device (2.5 ulp in Vulkan): a pixel's integer disparity or its validity may differ only at a
// tie or on a check's edge. The share of the pixels with a disparity on either side.
inline constexpr Tolerance kStereoDisparity{"stereo_disparity", "share", 5e-3, 0,
                                            "the same integer function: 99.5% the same integer disparity"};
inline constexpr Tolerance kStereoDisparityOff{"stereo_disparity_off", "px", 1.0, 0, "the rest within a pixel"};
// The cloud from the same disparities: reprojected in float on the device against double, about
// 1e-7 of 3 m. Its left pixel is the rectification map's source rounded, on both sides.
inline constexpr Tolerance kStereoPoints{"stereo_points", "mm", 0.01, 0, "float against double at 3 m: 1e-6 m"};
inline constexpr Tolerance kStereoPixels{"stereo_pixels", "share", 0, 0, "the same map entry, rounded the same way"};

// The closest point, its distance and normal where both pick the same triangle: both finish it
// in double (the device transforms the point as the host does; measured 6e-16 m apart).
inline constexpr Tolerance kClosestPoint{"prune_distance", "m", 1e-12, 0,
                                         "same triangles finished in double: equal up to double rounding"};
// The share of points whose triangle differs: the device searches in float, so a near-tie may
// go the other way (measured 0 of 4,001).
inline constexpr Tolerance kClosestTriangle{"closest_triangle", "points", 0, 1e-3,
                                            "a float search picks another triangle only at a near-tie"};

// The medial axis's slices: the same members' planes, summed in another fixed order (strided
// over the lanes, then a tree) and solved by Cholesky against Eigen's LDLT: rounding only, 1e-13
// m of a slice point about 3 m from the camera; the spread, a median of residuals, likewise.
inline constexpr Tolerance kMedialAxis{"medial_axis", "mm", 1e-6, 0,
                                       "the same planes in another fixed order: equal up to rounding (measured 5e-11 mm)"};

// ICP's pose: the same correspondences in double, its sums in another fixed order on the device.
// That rounding (1e-11 mm after one iteration) does not stay there: where the cloud holds a
// direction weakly (the shaft's roll, its slide), the iterations overshoot back and forth along
// it and the two sides' difference grows about 2x an iteration up to ICP's cap of 30 (measured
// on compare's shot: 1e-11 mm at 1, 1e-6 mm at 20, 2.4e-3 mm at 30; at most 0.018 mm on the
// demo's 59 tracked frames). The bound is a thirtieth of the stereo noise, far under anything
// downstream resolves; the rotation's turns the blade end, 1.5 m from the butt, by as much.
inline constexpr Tolerance kIcpTranslation{"icp_translation", "mm", 0.1, 0,
                                           "rounding grown by the iterations (0.018 mm measured): a thirtieth of the stereo noise"};
inline constexpr Tolerance kIcpRotation{"icp_rotation", "deg", 4e-3, 0,
                                        "likewise: turns the blade end by the translation's bound"};

// RANSAC's scores: correctly rounded +, -, * with contraction off on both sides.
inline constexpr Tolerance kCurveInliers{"curve_inliers", "points", 0, 0,
                                         "the same drawn hypotheses and integer scores: same inliers"};

// The bend step: an iterative solve in float, stopped at a relative residual of 5e-5, against the
// LDLT reference at 1e-6 m steps (compare on the demo shot's first 24 frames: 0.053 mm at most).
inline constexpr Tolerance kFemPositions{"fem_positions", "mm", 0.1, 0,
                                         "a tenth of a millimetre, a thirtieth of the shaft RMS error against the truth"};

// The bend search: the same pairs in double (nearest cloud points of a hashed grid against a k-d
// tree, ties to the lower index on the device), the rigid fits' sums in another fixed order and
// about another point. A candidate's score sums 1 - (d/r)^2 over its covered vertices. Measured
// 1.3e-10 for both on compare's shot and the parity tests; a pair that went the other way at a
// reach's edge would move a score by up to one vertex's share.
inline constexpr Tolerance kBendSearchScore{"bend_search_score", "vertices", 1e-6, 0,
                                            "the same pairs, rounding only: a millionth of a vertex's share (1.3e-10 measured)"};
inline constexpr Tolerance kBendSearchShape{"bend_search_shape", "mm", 1e-6, 0,
                                            "the same rigid fits to rounding: a nanometre (1.3e-10 mm measured)"};

// The shaft offsets of a bent shape (swing rotations, then the rest offsets turned): the same
// sums in the same order and the same Newton polar iteration in double; fused multiply-adds on
// the device round otherwise. A nanometre on offsets of about 15 mm.
inline constexpr Tolerance kShaftOffsets{"shaft_offsets", "mm", 1e-6, 0,
                                         "the same sums, order and polar iteration in double: a nanometre"};

// End to end, each backend on its own track (issue 15's parity): identical tracks are not asked
// for, and single frames part where RANSAC's near-equal consensus sets or a near-tie in a search
// go another way (up to 5.5 degrees at the demo shot's spring-back). So the shot's maximum A-B
// and A-C angles, and the median frame's RMS distance between the two shapes.
inline constexpr Tolerance kBendAngles{"bend_angles", "deg", 0.2, 0, "end to end: the shot's maximum A-B and A-C within 0.2 degrees"};
inline constexpr Tolerance kShape{"shape", "mm", 1.0, 0, "end to end: the median frame's RMS apart, a third of the shaft RMS error"};

}  // namespace sb::parity
