// Parity of the GPU curve RANSAC with its CPU reference (reconstruction/curve_ransac.h), and
// what one call moves between host and device.
#include <gtest/gtest.h>

#include <algorithm>
#include <iostream>
#include <random>

#include "reconstruction/curve_ransac.h"
#include "runtime_gpu_test.h"

namespace sb {
namespace {

using CurveRansacGpu = gpu::testing::GpuTest;

Vec3 truth(double t) { return {0.3 + t, 0.1 - 0.05 * t * t, 2.7 + 0.02 * t}; }

// 74 noisy points 2 cm apart on the curve, every 9th moved 36 mm (glove-like outliers).
void noisy_curve(std::vector<double>& s, std::vector<Vec3>& points) {
  std::mt19937 rng(9);
  std::normal_distribution<double> noise(0, 0.0015);
  for (int i = 0; i < 74; ++i) {
    const double t = 0.02 * i;
    s.push_back(t);
    Vec3 p = truth(t) + Vec3(noise(rng), noise(rng), noise(rng));
    if (i % 9 == 4) p += Vec3(0, 0.03, 0.02);
    points.push_back(p);
  }
}

// The same winner (index, inlier count, sample) and the same refitted inliers.
void expect_same_winner(const CurveRansacResult& a, const CurveRansacResult& b) {
  ASSERT_TRUE(a.ok) << a.failure;
  ASSERT_TRUE(b.ok) << b.failure;
  EXPECT_EQ(a.best_hypothesis, b.best_hypothesis);
  EXPECT_EQ(a.best_inliers, b.best_inliers);
  EXPECT_EQ(a.best_sample, b.best_sample);
  EXPECT_EQ(a.inliers, b.inliers);  // parity::kCurveInliers: none differ
}

// The GPU's result (with its scores read back) equal to the CPU's in every part.
void expect_same(const CurveRansacResult& c, const CurveRansacResult& g) {
  expect_same_winner(c, g);
  ASSERT_TRUE(g.ok);
  ASSERT_FALSE(g.scores.empty());
  EXPECT_EQ(c.scores, g.scores);
  // The winner is the first of the largest scores.
  const auto first = std::max_element(g.scores.begin(), g.scores.end());
  EXPECT_EQ(g.best_hypothesis, first - g.scores.begin());
  EXPECT_EQ(g.best_inliers, *first);
}

// Both stages score the same uploaded samples, and the scorer uses only correctly rounded +, -,
// * with contraction off on both sides, so every hypothesis' inlier count is equal; the device's
// selection keeps the CPU's rule (most inliers, ties to the lowest index), so the same
// hypothesis wins with the same sample, and the inliers are the same.
TEST_F(CurveRansacGpu, PicksTheSameHypothesis) {
  std::vector<double> s;
  std::vector<Vec3> points;
  noisy_curve(s, points);
  CpuCurveRansac cpu;
  GpuCurveRansac gpu_ransac(context(), {}, /*read_back_scores=*/true);
  const CurveRansacResult c = cpu.run(s, points), g = gpu_ransac.run(s, points);
  ASSERT_EQ(g.scores.size(), static_cast<std::size_t>(CurveRansacOptions{}.hypotheses));
  ASSERT_EQ(c.best_sample.size(), 6u);
  expect_same(c, g);
  double worst = 0;
  for (int i = 0; i < 74; ++i) worst = std::max(worst, (g.curve.at(0.02 * i) - truth(0.02 * i)).norm());
  EXPECT_LT(worst, 0.002);
  std::cout << "curve ransac 74 pts x 30000: cpu " << c.wall_ms << " ms, gpu " << g.wall_ms << " ms ("
            << g.gpu_ms.value_or(-1) << " ms dispatch); winner " << g.best_hypothesis << " with " << g.best_inliers
            << " inliers (" << std::count(g.scores.begin(), g.scores.end(), g.best_inliers)
            << " hypotheses with that count), max error " << worst * 1000 << " mm\n";
  // Another seed and a count that is not a multiple of the workgroup: still the same on both.
  CurveRansacOptions other;
  other.seed = 0x123456789abcdefULL;
  other.hypotheses = 1000;
  expect_same(CpuCurveRansac(other).run(s, points), GpuCurveRansac(context(), other, true).run(s, points));
  const CurveRansacResult few = gpu_ransac.run({0, 1, 2}, {Vec3::Zero(), Vec3::Ones(), Vec3::UnitX()});
  EXPECT_FALSE(few.ok);
}

// Ties: 8 points exactly on a quadratic, so every hypothesis (6 of them) counts all 8 as
// inliers, over 4 workgroups; the lowest index must win on the device as on the CPU.
TEST_F(CurveRansacGpu, TiesGoToTheLowestHypothesis) {
  std::vector<double> s;
  std::vector<Vec3> points;
  for (int i = 0; i < 8; ++i) {
    s.push_back(0.1 * i);
    points.push_back(truth(0.1 * i));
  }
  CurveRansacOptions few;
  few.hypotheses = 200;
  const CurveRansacResult c = CpuCurveRansac(few).run(s, points);
  const CurveRansacResult g = GpuCurveRansac(context(), few, true).run(s, points);
  expect_same(c, g);
  EXPECT_GT(std::count(g.scores.begin(), g.scores.end(), g.best_inliers), 1);  // a real tie
}

// One call is one submission: up go the points (16 bytes each) and their count, the samples
// are drawn on the device; back come the winner's index, count and sample (32 bytes), not the 30,000 scores.
// The winner is the one the read-back run reports.
TEST_F(CurveRansacGpu, ReadsBackOnlyTheWinner) {
  std::vector<double> s;
  std::vector<Vec3> points;
  noisy_curve(s, points);
  GpuCurveRansac lean(context()), full(context(), {}, /*read_back_scores=*/true);
  const CurveRansacResult f = full.run(s, points);
  const gpu::GpuCounters before = context().counters();
  const CurveRansacResult g = lean.run(s, points);
  const gpu::GpuCounters call = context().counters() - before;
  expect_same_winner(f, g);
  EXPECT_TRUE(g.scores.empty());
  EXPECT_EQ(call.submissions, 1u);
  EXPECT_EQ(call.waits, 1u);
  EXPECT_LE(call.bytes_up, 16 * points.size() + 4);
  EXPECT_LE(call.bytes_down, 64u);
  std::cout << "one call: " << call.submissions << " submission, " << call.dispatches << " dispatches, "
            << call.bytes_up << " bytes up, " << call.bytes_down << " bytes down\n";
}

}  // namespace
}  // namespace sb
