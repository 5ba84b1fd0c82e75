// The shaft's axis curve handed to the bend step: a least-squares fit in the axial position s
// over the RANSAC curve's inliers. RANSAC's quadratic only picks the inliers.
//
// Why two cubic pieces: between point loads a beam's bending moment, and so its curvature, is
// linear in s, and a shaft is loaded at the hands and the blade: its curvature peaks at the
// bottom hand. One cubic has linear curvature across the whole shaft and cannot follow that
// peak (on synthetic slap shots it missed the peak A-B angle by 1.4 degrees; a quadratic, with
// constant curvature, by more). A cubic spline with a knot at the bottom hand can. The bottom
// hand hides the shaft, so it is where the samples have their widest gap.
#pragma once

#include <algorithm>
#include <array>
#include <cstdint>
#include <vector>

#include "geometry/types.h"

namespace sb {

struct ShaftCurve {
  double s_min = 0, s_max = 0;  // the fitted range
  // p(s) = c0 + c1 s + c2 s^2 + c3 s^3 + jump (s - knot)^3 for s > knot (s and p in m): two
  // cubics meeting at the knot with the same position, tangent and curvature. jump = 0: one cubic.
  std::array<Vec3, 4> c{Vec3::Zero(), Vec3::Zero(), Vec3::Zero(), Vec3::Zero()};
  double knot = 0;
  Vec3 jump = Vec3::Zero();
  // Outside [s_min, s_max] the curve goes on straight along its end tangent: a polynomial's
  // end swings wide where there are no samples (the hosel is often hidden near the peak), and
  // a beam past its last load is nearly straight.
  Vec3 at(double s) const {
    const double e = std::clamp(s, s_min, s_max);
    return polynomial(e) + (s - e) * derivative(e);
  }
  Vec3 tangent(double s) const { return derivative(std::clamp(s, s_min, s_max)); }
  Vec3 polynomial(double s) const {
    const double d = std::max(0.0, s - knot);
    return c[0] + s * (c[1] + s * (c[2] + s * c[3])) + d * d * d * jump;
  }
  Vec3 derivative(double s) const {
    const double d = std::max(0.0, s - knot);
    return c[1] + s * (2.0 * c[2] + s * 3.0 * c[3]) + 3.0 * d * d * jump;
  }
};

struct ShaftCurveOptions {
  int degree = 3;  // 2 or 3; with fewer than degree + 3 points, one less
  // Cubics only: a knot at the middle of the widest gap between the samples used when it is at
  // least this wide (m; 0: never) and has knot_min_samples on each side; else one cubic.
  double knot_min_gap_m = 0.05;
  int knot_min_samples = 4;
  // Then refitted robust_iterations times to every point given, each weighted by Tukey's
  // biweight of its distance from the last fit (scale robust_scale_m; 0: the plain fit on `use`
  // alone), the knot kept where the first fit put it.
  double robust_scale_m = 0.010;
  int robust_iterations = 10;
};

// A least-squares fit to the points `use` names; then, with options.robust_scale_m, the robust
// refits over all the points, so that the curve follows the slices that RANSAC's quadratic
// misses (past the bottom glove, at the hosel: a shaft's curvature is not constant) and drops
// those far off. Throws std::invalid_argument with fewer than 3 points in `use`.
ShaftCurve fit_shaft_curve(const std::vector<double>& s, const std::vector<Vec3>& points,
                           const std::vector<std::uint32_t>& use, const ShaftCurveOptions& options = {});

}  // namespace sb
