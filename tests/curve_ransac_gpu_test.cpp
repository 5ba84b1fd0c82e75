// Parity of the GPU curve RANSAC scorer with its CPU reference (reconstruction/curve_ransac.h).
#include <gtest/gtest.h>

#include <iostream>
#include <random>

#include "reconstruction/curve_ransac.h"
#include "runtime_gpu_test.h"

namespace sb {
namespace {

using CurveRansacGpu = gpu::testing::GpuTest;

// Curve RANSAC: the scorer uses only correctly rounded +, -, * with contraction off on both
// sides, so every hypothesis' inlier count is equal and the same hypothesis wins.
TEST_F(CurveRansacGpu, PicksTheSameHypothesis) {
  std::mt19937 rng(9);
  std::normal_distribution<double> noise(0, 0.0015);
  std::vector<double> s;
  std::vector<Vec3> points;
  for (int i = 0; i < 74; ++i) {
    const double t = 0.02 * i;
    s.push_back(t);
    Vec3 p(0.3 + t, 0.1 - 0.05 * t * t, 2.7 + 0.02 * t);
    p += Vec3(noise(rng), noise(rng), noise(rng));
    if (i % 9 == 4) p += Vec3(0, 0.03, 0.02);  // glove-like outliers
    points.push_back(p);
  }
  CpuCurveRansac cpu;
  GpuCurveRansac gpu_ransac(context());
  const CurveRansacResult c = cpu.run(s, points), g = gpu_ransac.run(s, points);
  ASSERT_TRUE(c.ok) << c.failure;
  ASSERT_TRUE(g.ok) << g.failure;
  EXPECT_EQ(c.scores, g.scores);
  EXPECT_EQ(c.best_hypothesis, g.best_hypothesis);
  EXPECT_EQ(c.inliers, g.inliers);  // parity::kCurveInliers: none differ
  double worst = 0;
  for (int i = 0; i < 74; ++i) {
    const double t = 0.02 * i;
    worst = std::max(worst, (g.curve.at(t) - Vec3(0.3 + t, 0.1 - 0.05 * t * t, 2.7 + 0.02 * t)).norm());
  }
  EXPECT_LT(worst, 0.002);
  std::cout << "curve ransac 74 pts x 30000: cpu " << c.wall_ms << " ms, gpu " << g.wall_ms << " ms ("
            << g.gpu_ms.value_or(-1) << " ms dispatch); winner " << g.best_hypothesis << " with " << g.best_inliers
            << " inliers, max error " << worst * 1000 << " mm\n";
  const CurveRansacResult few = gpu_ransac.run({0, 1, 2}, {Vec3::Zero(), Vec3::Ones(), Vec3::UnitX()});
  EXPECT_FALSE(few.ok);
}

}  // namespace
}  // namespace sb
