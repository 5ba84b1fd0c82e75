// The CPU curve RANSAC (reconstruction/curve_ransac.h) against a known quadratic: noisy samples
// of it with outliers among them.
#include <gtest/gtest.h>

#include <array>
#include <iostream>
#include <random>
#include <set>

#include "reconstruction/curve_ransac.h"

namespace sb {
namespace {

// A bent shaft's medial axis in the camera frame, 2.7 m away: quadratic in s, so the stage's
// model holds it exactly.
Vec3 truth(double s) { return {0.3 + s, 0.1 - 0.05 * s * s, 2.7 + 0.02 * s}; }

constexpr double kNoise = 0.0015;  // m, the largest offset per axis

struct Samples {
  std::vector<double> s;
  std::vector<Vec3> points;
  std::vector<std::uint32_t> clean;  // indices of the points that are not outliers
};

// 74 points 2 cm apart along the curve. The noise is uniform in +-kNoise per axis, so a clean
// point is at most sqrt(3) kNoise = 2.6 mm from the curve: inside the 4 mm inlier distance
// with 1.4 mm to spare for the fit's error. Every 9th point is moved 36 mm (a glove).
Samples noisy_curve_with_outliers() {
  std::mt19937 rng(9);
  std::uniform_real_distribution<double> noise(-kNoise, kNoise);
  Samples out;
  for (std::uint32_t i = 0; i < 74; ++i) {
    const double s = 0.02 * i;
    Vec3 p = truth(s) + Vec3(noise(rng), noise(rng), noise(rng));
    if (i % 9 == 4)
      p += Vec3(0, 0.03, 0.02);
    else
      out.clean.push_back(i);
    out.s.push_back(s);
    out.points.push_back(p);
  }
  return out;
}

// The inliers are exactly the clean points: all 66 of them, none of the 8 outliers. The curve
// is within the noise of the truth: at most 1 mm from it over the sampled range, below the
// 1.5 mm bound of the noise per axis (least squares over 66 points averages it down; measured
// 0.68 mm, the largest near an end). The RMSE is the noise's: uniform in +-kNoise per axis is
// kNoise RMS in 3D; within 20% (measured 1.55 mm).
TEST(CurveRansac, InliersAreTheCleanPointsAndTheCurveIsTheTruth) {
  const Samples d = noisy_curve_with_outliers();
  const CurveRansacResult r = CpuCurveRansac().run(d.s, d.points);
  ASSERT_TRUE(r.ok) << r.failure;
  EXPECT_EQ(r.inliers, d.clean);
  double worst = 0;
  for (double s = 0; s <= d.s.back(); s += 0.005) worst = std::max(worst, (r.curve.at(s) - truth(s)).norm());
  EXPECT_LT(worst, 0.001);
  EXPECT_NEAR(r.rmse, kNoise, 0.2 * kNoise);
  // The winning hypothesis, before the refit, saw most of the clean points.
  EXPECT_GE(r.best_inliers, d.clean.size() * 9 / 10);
  EXPECT_LE(r.best_inliers, d.clean.size());
  EXPECT_EQ(r.scores.size(), static_cast<std::size_t>(CurveRansacOptions{}.hypotheses));
  std::cout << "curve: " << r.inliers.size() << " inliers of " << d.points.size() << " (" << d.clean.size()
            << " clean), winner " << r.best_hypothesis << " with " << r.best_inliers << ", largest error "
            << worst * 1000 << " mm, rmse " << r.rmse * 1000 << " mm, " << r.wall_ms << " ms\n";
}

// A seed gives the same result every time, bit for bit, on another stage object too; another
// seed draws other samples (other scores) and still finds the same inliers.
TEST(CurveRansac, SeedMakesItRepeatable) {
  const Samples d = noisy_curve_with_outliers();
  const CurveRansacResult a = CpuCurveRansac().run(d.s, d.points);
  CpuCurveRansac stage;
  const CurveRansacResult b = stage.run(d.s, d.points), c = stage.run(d.s, d.points);
  for (const CurveRansacResult* r : {&b, &c}) {
    ASSERT_TRUE(r->ok) << r->failure;
    EXPECT_EQ(r->scores, a.scores);
    EXPECT_EQ(r->best_hypothesis, a.best_hypothesis);
    EXPECT_EQ(r->inliers, a.inliers);
    EXPECT_EQ(r->curve.a, a.curve.a);
    EXPECT_EQ(r->curve.b, a.curve.b);
    EXPECT_EQ(r->curve.c, a.curve.c);
    EXPECT_EQ(r->rmse, a.rmse);
  }
  CurveRansacOptions other;
  other.seed = 2;
  const CurveRansacResult o = CpuCurveRansac(other).run(d.s, d.points);
  ASSERT_TRUE(o.ok) << o.failure;
  EXPECT_NE(o.scores, a.scores);
  EXPECT_EQ(o.inliers, a.inliers);
}

// Input it cannot fit fails with the reason: fewer than 6 points, s and points of different
// lengths, a non-finite point, and points with no curve among them (a scatter over a metre,
// where no hypothesis reaches min_inliers 20).
// A hypothesis' sample: 6 distinct indices below the point count, a function of the seed and
// the hypothesis alone (the device draws the same, curve_ransac_gpu_test), every index drawn
// about as often; on exactly 6 points, the 6 of them.
TEST(CurveRansac, SamplesAreDistinctAndDependOnSeedAndHypothesisAlone) {
  std::vector<std::size_t> hits(50, 0);
  for (std::uint32_t h = 0; h < 2000; ++h) {
    std::array<std::uint32_t, 6> a{}, b{};
    draw_curve_sample(7, h, 50, a.data());
    draw_curve_sample(7, h, 50, b.data());
    EXPECT_EQ(a, b);
    std::set<std::uint32_t> distinct(a.begin(), a.end());
    EXPECT_EQ(distinct.size(), 6u);
    for (const std::uint32_t v : a) {
      ASSERT_LT(v, 50u);
      ++hits[v];
    }
  }
  for (const std::size_t n : hits) EXPECT_NEAR(static_cast<double>(n), 2000.0 * 6 / 50, 80) << "an index drawn too rarely or too often";
  std::array<std::uint32_t, 6> other{}, first{};
  draw_curve_sample(7, 0, 50, first.data());
  draw_curve_sample(8, 0, 50, other.data());
  EXPECT_NE(first, other);
  std::array<std::uint32_t, 6> six{};
  draw_curve_sample(7, 3, 6, six.data());
  EXPECT_EQ(std::set<std::uint32_t>(six.begin(), six.end()), (std::set<std::uint32_t>{0, 1, 2, 3, 4, 5}));
}

TEST(CurveRansac, UnusableInputFailsWithAReason) {
  const Samples d = noisy_curve_with_outliers();
  CpuCurveRansac stage;
  const auto expect_failure = [](const CurveRansacResult& r, const std::string& reason) {
    EXPECT_FALSE(r.ok);
    EXPECT_NE(r.failure.find(reason), std::string::npos) << r.failure;
    std::cout << r.failure << "\n";
  };
  const std::vector<double> s5(d.s.begin(), d.s.begin() + 5);
  const std::vector<Vec3> p5(d.points.begin(), d.points.begin() + 5);
  expect_failure(stage.run(s5, p5), "5 medial points, fewer than 6");
  // Six clean points, the sample size, are enough: every hypothesis fits them all.
  std::vector<double> s6;
  std::vector<Vec3> p6;
  for (std::size_t k = 0; k < 6; ++k) {
    s6.push_back(d.s[d.clean[12 * k]]);
    p6.push_back(d.points[d.clean[12 * k]]);
  }
  const CurveRansacResult six = stage.run(s6, p6);
  EXPECT_TRUE(six.ok) << six.failure;
  EXPECT_EQ(six.inliers.size(), 6u);
  expect_failure(stage.run(s5, d.points), "differ in number");
  std::vector<Vec3> with_nan = d.points;
  with_nan[7].y() = std::nan("");
  expect_failure(stage.run(d.s, with_nan), "non-finite");
  std::mt19937 rng(4);
  std::uniform_real_distribution<double> metre(-0.5, 0.5);
  std::vector<Vec3> scatter;
  for (std::size_t i = 0; i < d.s.size(); ++i) scatter.push_back(Vec3(metre(rng), metre(rng), 2.7 + metre(rng)));
  CurveRansacOptions options;
  options.min_inliers = 20;
  expect_failure(CpuCurveRansac(options).run(d.s, scatter), "best hypothesis has");
}

}  // namespace
}  // namespace sb
