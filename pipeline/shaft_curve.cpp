#include "pipeline/shaft_curve.h"

#include <Eigen/QR>

#include <algorithm>
#include <stdexcept>

namespace sb {

ShaftCurve fit_shaft_curve(const std::vector<double>& s, const std::vector<Vec3>& points,
                           const std::vector<std::uint32_t>& use, int degree) {
  if (use.size() < 3) throw std::invalid_argument("shaft curve: fewer than 3 points");
  degree = std::clamp(degree, 2, 3);
  if (use.size() < static_cast<std::size_t>(degree + 3)) degree = 2;
  ShaftCurve curve;
  curve.s_min = curve.s_max = s[use.front()];
  for (std::uint32_t i : use) curve.s_min = std::min(curve.s_min, s[i]), curve.s_max = std::max(curve.s_max, s[i]);
  // Solved in u = (s - m) / h in [-1, 1] for conditioning, then expanded into powers of s.
  const double m = 0.5 * (curve.s_min + curve.s_max), h = std::max(0.5 * (curve.s_max - curve.s_min), 1e-6);
  const auto n = static_cast<Eigen::Index>(use.size());
  Eigen::MatrixXd a(n, degree + 1), b(n, 3);
  for (Eigen::Index r = 0; r < n; ++r) {
    const auto i = use[static_cast<std::size_t>(r)];
    const double u = (s[i] - m) / h;
    double power = 1;
    for (int k = 0; k <= degree; ++k, power *= u) a(r, k) = power;
    b.row(r) = points[i].transpose();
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
  return curve;
}

}  // namespace sb
