// Compiled with -ffp-contract=off (see CMakeLists.txt): score_curve_hypothesis must round
// exactly like compute_shaders/curve_ransac.comp.
#include "reconstruction/curve_ransac.h"

#include <Eigen/Dense>

#include <algorithm>

#include "compute_shaders/curve_ransac.h"
#include "geometry/parallel.h"
#include "geometry/philox.h"
#include "geometry/stats.h"
#include "reconstruction/internal.h"

namespace sb {

void CurveRansacResult::take(const CurveChoice& chosen) {
  best_hypothesis = chosen.hypothesis;
  best_inliers = chosen.inliers;
  best_sample = chosen.sample;
  gpu_ms = chosen.gpu_ms;
}

float curve_tolerance_squared(const CurveRansacOptions& options) {
  return static_cast<float>(options.inlier_distance * options.inlier_distance);
}

void draw_curve_sample(std::uint64_t seed, std::uint32_t hypothesis, std::uint32_t point_count, std::uint32_t* out) {
  const PhiloxKey key{static_cast<std::uint32_t>(seed), static_cast<std::uint32_t>(seed >> 32)};
  const auto fresh = [&](std::size_t k, std::uint32_t v) { return std::find(out, out + k, v) == out + k; };
  std::size_t k = 0;
  PhiloxCounter block{};
  for (std::uint32_t draw = 0; draw < CURVE_MAX_DRAWS && k < CURVE_SAMPLE_SIZE; ++draw) {
    if (draw % 4 == 0) block = philox4x32_10({hypothesis, draw / 4, 0, 0}, key);
    const auto v = static_cast<std::uint32_t>((std::uint64_t{block[draw % 4]} * point_count) >> 32);
    if (fresh(k, v)) out[k++] = v;
  }
  for (std::uint32_t v = 0; k < CURVE_SAMPLE_SIZE; ++v)
    if (fresh(k, v)) out[k++] = v;
}

CurveProblem make_curve_problem(const std::vector<double>& s, const std::vector<Vec3>& points,
                                const CurveRansacOptions& options, bool draw_samples) {
  CurveProblem p;
  const std::size_t n = points.size();
  if (n == 0) return p;
  const auto [lo, hi] = std::minmax_element(s.begin(), s.end());
  p.centre = 0.5 * (*lo + *hi);
  p.half_length = std::max(0.5 * (*hi - *lo), kCurveMinHalfLength);
  for (const Vec3& x : points) p.origin += x;
  p.origin /= static_cast<double>(n);
  p.data.resize(4 * n);
  for (std::size_t i = 0; i < n; ++i) {
    const Vec3 x = points[i] - p.origin;
    p.data[4 * i] = static_cast<float>((s[i] - p.centre) / p.half_length);
    for (int k = 0; k < 3; ++k) p.data[4 * i + 1 + static_cast<std::size_t>(k)] = static_cast<float>(x[k]);
  }
  p.tolerance_squared = curve_tolerance_squared(options);
  p.min_determinant = kCurveMinDeterminant;
  p.seed = options.seed;
  if (n >= CURVE_SAMPLE_SIZE) p.hypothesis_count = static_cast<std::size_t>(std::max(0, options.hypotheses));
  if (draw_samples) {
    p.samples.resize(p.hypothesis_count * CURVE_SAMPLE_SIZE);
    parallel_for(p.hypothesis_count, [&](std::size_t begin, std::size_t end) {
      for (std::size_t h = begin; h < end; ++h)
        draw_curve_sample(p.seed, static_cast<std::uint32_t>(h), static_cast<std::uint32_t>(n),
                          &p.samples[h * CURVE_SAMPLE_SIZE]);
    });
  }
  return p;
}

std::uint32_t score_curve_hypothesis(const CurveProblem& p, std::size_t h) {
  float s0 = 0, s1 = 0, s2 = 0, s3 = 0, s4 = 0;
  float t0[3] = {0, 0, 0}, t1[3] = {0, 0, 0}, t2[3] = {0, 0, 0};
  for (std::size_t k = 0; k < CURVE_SAMPLE_SIZE; ++k) {
    const float* q = &p.data[4 * p.samples[h * CURVE_SAMPLE_SIZE + k]];
    const float u = q[0];
    const float u2 = u * u;
    s0 = s0 + 1.0f;
    s1 = s1 + u;
    s2 = s2 + u2;
    s3 = s3 + u2 * u;
    s4 = s4 + u2 * u2;
    for (int j = 0; j < 3; ++j) {
      t0[j] = t0[j] + q[1 + j];
      t1[j] = t1[j] + q[1 + j] * u;
      t2[j] = t2[j] + q[1 + j] * u2;
    }
  }
  const float a00 = s2 * s4 - s3 * s3;
  const float a01 = s2 * s3 - s1 * s4;
  const float a02 = s1 * s3 - s2 * s2;
  const float a11 = s0 * s4 - s2 * s2;
  const float a12 = s1 * s2 - s0 * s3;
  const float a22 = s0 * s2 - s1 * s1;
  const float det = s0 * a00 + s1 * a01 + s2 * a02;
  if (!(det > p.min_determinant)) return 0;
  float ca[3], cb[3], cc[3];
  for (int j = 0; j < 3; ++j) {
    ca[j] = t0[j] * a00 + t1[j] * a01 + t2[j] * a02;
    cb[j] = t0[j] * a01 + t1[j] * a11 + t2[j] * a12;
    cc[j] = t0[j] * a02 + t1[j] * a12 + t2[j] * a22;
  }
  const float limit = p.tolerance_squared * (det * det);
  std::uint32_t inliers = 0;
  const std::size_t n = p.data.size() / 4;
  for (std::size_t i = 0; i < n; ++i) {
    const float* q = &p.data[4 * i];
    const float u = q[0];
    float e[3];
    for (int j = 0; j < 3; ++j) e[j] = q[1 + j] * det - (ca[j] + cb[j] * u + cc[j] * (u * u));
    const float e2 = e[0] * e[0] + e[1] * e[1] + e[2] * e[2];
    if (e2 < limit) ++inliers;
  }
  return inliers;
}

void CpuCurveRansac::choose(const CurveProblem& problem, CurveRansacResult& result) {
  result.scores.resize(problem.hypotheses());
  parallel_for(result.scores.size(), [&](std::size_t begin, std::size_t end) {
    for (std::size_t h = begin; h < end; ++h) result.scores[h] = score_curve_hypothesis(problem, h);
  });
  // The first of the largest: most inliers, ties to the lowest index, as the device picks.
  for (std::size_t h = 0; h < result.scores.size(); ++h) {
    if (result.best_hypothesis < 0 || result.scores[h] > result.best_inliers) {
      result.best_hypothesis = static_cast<int>(h);
      result.best_inliers = result.scores[h];
    }
  }
  const auto first = problem.samples.begin() + static_cast<std::ptrdiff_t>(result.best_hypothesis) * CURVE_SAMPLE_SIZE;
  result.best_sample.assign(first, first + CURVE_SAMPLE_SIZE);
}

namespace {

// Least squares x = a + b u + c u^2 on the given points (double).
bool fit_quadratic(const CurveProblem& p, const std::vector<std::uint32_t>& idx, QuadraticCurve& curve) {
  if (idx.size() < 3) return false;
  Eigen::MatrixXd A(idx.size(), 3);
  Eigen::MatrixXd B(idx.size(), 3);
  for (std::size_t r = 0; r < idx.size(); ++r) {
    const float* q = &p.data[4 * idx[r]];
    const double u = q[0];
    A.row(static_cast<Eigen::Index>(r)) << 1.0, u, u * u;
    B.row(static_cast<Eigen::Index>(r)) << q[1], q[2], q[3];
  }
  const Eigen::MatrixXd X = A.colPivHouseholderQr().solve(B);
  if (!X.allFinite()) return false;
  curve.a = X.row(0).transpose();
  curve.b = X.row(1).transpose();
  curve.c = X.row(2).transpose();
  curve.origin = p.origin;
  curve.centre = p.centre;
  curve.half_length = p.half_length;
  return true;
}

double curve_distance(const CurveProblem& p, const QuadraticCurve& c, std::size_t i) {
  const float* q = &p.data[4 * i];
  const double u = q[0];
  return (Vec3(q[1], q[2], q[3]) - (c.a + c.b * u + c.c * (u * u))).norm();
}

}  // namespace

CurveRansacResult CurveRansacStage::run(const std::vector<double>& s, const std::vector<Vec3>& points,
                                        const std::optional<CurveChoice>& chosen) {
  const auto start = detail::Clock::now();
  CurveRansacResult result;
  const auto done = [&](std::string failure) {
    result.failure = std::move(failure);
    result.ok = result.failure.empty();
    result.wall_ms = ms_since(start);
    return result;
  };
  if (s.size() != points.size()) return done("curve: s and points differ in number");
  if (points.size() < CURVE_SAMPLE_SIZE)
    return done("curve: " + std::to_string(points.size()) + " medial points, fewer than 6");
  for (std::size_t i = 0; i < points.size(); ++i)
    if (!points[i].allFinite() || !std::isfinite(s[i])) return done("curve: non-finite medial point");
  // No hypotheses: no winner and 0 inliers, so the frame fails below.
  const CurveProblem problem = make_curve_problem(s, points, options_, !chosen && !draws_samples());
  if (chosen)
    result.take(*chosen);
  else if (problem.hypotheses() > 0)
    choose(problem, result);
  if (result.best_inliers < options_.min_inliers)
    return done("curve: best hypothesis has " + std::to_string(result.best_inliers) + " inliers");
  // Refit on the winner's inliers (double), then once more on the refitted curve's inliers.
  const std::size_t n = points.size();
  QuadraticCurve hypothesis;
  if (!fit_quadratic(problem, result.best_sample, hypothesis)) return done("curve: degenerate winning sample");
  QuadraticCurve curve = hypothesis;
  for (int round = 0; round < 2; ++round) {
    std::vector<std::uint32_t> inliers;
    for (std::size_t i = 0; i < n; ++i)
      if (curve_distance(problem, curve, i) < options_.inlier_distance) inliers.push_back(static_cast<std::uint32_t>(i));
    if (inliers.size() < options_.min_inliers) break;
    QuadraticCurve refit;
    if (!fit_quadratic(problem, inliers, refit)) break;
    curve = refit;
    result.inliers = inliers;
  }
  if (result.inliers.empty()) return done("curve: refit found no inliers");
  double sq = 0;
  for (std::uint32_t i : result.inliers) sq += std::pow(curve_distance(problem, curve, i), 2);
  result.rmse = std::sqrt(sq / static_cast<double>(result.inliers.size()));
  result.curve = curve;
  return done("");
}

}  // namespace sb
