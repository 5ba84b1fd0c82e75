#include "pipeline/shaft_curve.h"

#include <Eigen/QR>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace sb {

namespace {

// A weight below this leaves its point out of the fitted range (s_min, s_max), not only the sums.
constexpr double kNegligibleWeight = 1e-3;

// The middle of the widest gap between the sorted samples, where it qualifies; NaN otherwise.
double knot_at_widest_gap(std::vector<double> s, const ShaftCurveOptions& o) {
  double knot = std::numeric_limits<double>::quiet_NaN();
  if (o.knot_min_gap_m <= 0 || o.knot_min_samples < 1) return knot;
  std::sort(s.begin(), s.end());
  const auto first = static_cast<std::size_t>(o.knot_min_samples);
  double widest = o.knot_min_gap_m;
  for (std::size_t i = first; i + first <= s.size(); ++i) {
    if (s[i] - s[i - 1] >= widest) {
      widest = s[i] - s[i - 1];
      knot = 0.5 * (s[i] + s[i - 1]);
    }
  }
  return knot;
}

// The fit to the points `use` names, each row weighted by `weights` where given, with the knot at
// `knot_given` (NaN: none) or, without weights, at the widest gap of those points.
ShaftCurve fit_weighted(const std::vector<double>& s, const std::vector<Vec3>& points,
                        const std::vector<std::uint32_t>& use, const ShaftCurveOptions& options,
                        const std::vector<double>* weights, double knot_given) {
  int degree = std::clamp(options.degree, 2, 3);
  if (use.size() < static_cast<std::size_t>(degree + 3)) degree = 2;
  ShaftCurve curve;
  std::vector<double> used;
  for (std::uint32_t i : use) used.push_back(s[i]);
  curve.s_min = *std::min_element(used.begin(), used.end());
  curve.s_max = *std::max_element(used.begin(), used.end());
  const double knot = degree != 3 ? std::numeric_limits<double>::quiet_NaN()
                      : weights   ? knot_given
                                  : knot_at_widest_gap(used, options);
  const bool knotted = std::isfinite(knot);
  // Solved in u = (s - m) / h in [-1, 1] for conditioning, then expanded into powers of s.
  const double m = 0.5 * (curve.s_min + curve.s_max), h = std::max(0.5 * (curve.s_max - curve.s_min), 1e-6);
  const int columns = degree + 1 + (knotted ? 1 : 0);
  const auto n = static_cast<Eigen::Index>(use.size());
  Eigen::MatrixXd a(n, columns), b(n, 3);
  for (Eigen::Index r = 0; r < n; ++r) {
    const auto i = use[static_cast<std::size_t>(r)];
    const double u = (s[i] - m) / h;
    double power = 1;
    for (int k = 0; k <= degree; ++k, power *= u) a(r, k) = power;
    if (knotted) {
      const double d = std::max(0.0, (s[i] - knot) / h);
      a(r, degree + 1) = d * d * d;
    }
    b.row(r) = points[i].transpose();
    if (weights) {
      const double root = std::sqrt((*weights)[i]);
      a.row(r) *= root;
      b.row(r) *= root;
    }
  }
  const Eigen::MatrixXd in_u = a.colPivHouseholderQr().solve(b);  // row k: coefficient of u^k
  // u^k = sum_j binom(k, j) s^j (-m)^(k-j) / h^k
  for (int k = 0; k <= degree; ++k) {
    const Vec3 ck = in_u.row(k).transpose() / std::pow(h, k);
    double binom = 1;
    for (int j = 0; j <= k; ++j) {
      curve.c[static_cast<std::size_t>(j)] += binom * std::pow(-m, k - j) * ck;
      binom = binom * (k - j) / (j + 1);
    }
  }
  if (knotted) {
    curve.knot = knot;
    curve.jump = in_u.row(degree + 1).transpose() / (h * h * h);
  }
  return curve;
}

}  // namespace

ShaftCurve fit_shaft_curve(const std::vector<double>& s, const std::vector<Vec3>& points,
                           const std::vector<std::uint32_t>& use, const ShaftCurveOptions& options) {
  if (use.size() < 3) throw std::invalid_argument("shaft curve: fewer than 3 points");
  ShaftCurve curve = fit_weighted(s, points, use, options, nullptr, 0);
  if (!(options.robust_scale_m > 0)) return curve;
  const double knot = curve.jump.isZero() ? std::numeric_limits<double>::quiet_NaN() : curve.knot;
  std::vector<double> weights(s.size(), 0.0);
  for (int round = 0; round < options.robust_iterations; ++round) {
    std::vector<std::uint32_t> weighted;
    for (std::size_t i = 0; i < s.size(); ++i) {
      const double u = (points[i] - curve.at(s[i])).norm() / options.robust_scale_m;
      weights[i] = u < 1 ? (1 - u * u) * (1 - u * u) : 0.0;
      if (weights[i] > kNegligibleWeight) weighted.push_back(static_cast<std::uint32_t>(i));
    }
    if (weighted.size() < use.size() / 2 || weighted.size() < 3) break;  // the fit lost its points: keep the last
    curve = fit_weighted(s, points, weighted, options, &weights, knot);
  }
  return curve;
}

}  // namespace sb
