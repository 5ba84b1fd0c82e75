// The shaft's axis curve handed to the bend step: a least-squares polynomial in the axial
// position s over the RANSAC curve's inliers. RANSAC's quadratic only picks the inliers: a
// quadratic has constant curvature, while a shaft loaded at the hands and the blade bends most
// between them (on synthetic slap shots the quadratic missed the peak A-B and A-C angles by 1.4
// and 1.6 degrees, the cubic by less).
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "geometry/types.h"

namespace sb {

struct ShaftCurve {
  double s_min = 0, s_max = 0;    // the fitted range
  std::array<Vec3, 4> c{Vec3::Zero(), Vec3::Zero(), Vec3::Zero(), Vec3::Zero()};  // p(s) = c0 + c1 s + c2 s^2 + c3 s^3 (s and p in m)
  Vec3 at(double s) const { return c[0] + s * (c[1] + s * (c[2] + s * c[3])); }
  Vec3 tangent(double s) const { return c[1] + s * (2.0 * c[2] + s * 3.0 * c[3]); }
};

// Fits degree 2 or 3 (fewer than degree + 3 points: one degree less) to the points `use` picks.
// Throws std::invalid_argument with fewer than 3 points.
ShaftCurve fit_shaft_curve(const std::vector<double>& s, const std::vector<Vec3>& points,
                           const std::vector<std::uint32_t>& use, int degree = 3);

}  // namespace sb
