// The shaft curve the bend step follows: two cubics joined at the widest gap of the samples (the
// bottom hand), straight past the fitted range. CPU only, no shot.
#include "pipeline/shaft_curve.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numeric>
#include <random>

namespace {

using sb::ShaftCurve;
using sb::ShaftCurveOptions;
using sb::Vec3;

// Three-point bending of a unit-EI beam on supports at 0 and `span`, loaded at `load`: the
// deflection is a cubic on each side of the load, with a kink in the curvature there.
double deflection(double x, double span, double load) {
  const double a = load, b = span - load;
  return x <= a ? b * x * (span * span - b * b - x * x) / (6 * span)
                : a * (span - x) * (span * span - a * a - (span - x) * (span - x)) / (6 * span);
}

struct Samples {
  std::vector<double> s;
  std::vector<Vec3> points;
  std::vector<std::uint32_t> use;
};

// Every 2.5 cm (the medial slices) over [0.2, 1.4] m but none within 5 cm of the hand, 0.3 mm noise.
Samples bent_shaft(double hand, double scale) {
  Samples out;
  std::mt19937 rng(3);
  std::normal_distribution<double> noise(0.0, 3e-4);
  for (double s = 0.2; s <= 1.4; s += 0.025) {
    if (std::abs(s - hand) < 0.05) continue;
    out.s.push_back(s);
    out.points.push_back(Vec3(s, scale * deflection(s, 1.5, hand) + noise(rng), noise(rng)));
  }
  out.use.resize(out.s.size());
  std::iota(out.use.begin(), out.use.end(), 0u);
  return out;
}

double max_error_mm(const ShaftCurve& c, double hand, double scale) {
  double worst = 0;
  for (double s = 0.2; s <= 1.4; s += 0.005) worst = std::max(worst, std::abs(c.at(s).y() - scale * deflection(s, 1.5, hand)));
  return 1e3 * worst;
}

TEST(ShaftCurve, KnotAtTheHandGapFollowsThreePointBending) {
  const double hand = 0.66, scale = 0.5;  // about 9 cm of deflection at the hand
  const Samples d = bent_shaft(hand, scale);
  const ShaftCurve knotted = sb::fit_shaft_curve(d.s, d.points, d.use);
  ShaftCurveOptions plain;
  plain.knot_min_gap_m = 0;
  const ShaftCurve cubic = sb::fit_shaft_curve(d.s, d.points, d.use, plain);
  EXPECT_NEAR(knotted.knot, hand, 0.013) << "the middle of the gap";
  EXPECT_EQ(cubic.jump, Vec3::Zero());
  const double knotted_mm = max_error_mm(knotted, hand, scale), cubic_mm = max_error_mm(cubic, hand, scale);
  std::printf("  three-point bend, max error: two cubics %.2f mm, one cubic %.2f mm\n", knotted_mm, cubic_mm);
  EXPECT_LT(knotted_mm, 0.5) << "about the noise";
  EXPECT_GT(cubic_mm, 2 * knotted_mm);
}

TEST(ShaftCurve, NoKnotWithoutAWideEnoughGapOrSamplesOnBothSides) {
  Samples d = bent_shaft(0.66, 0.5);
  ShaftCurveOptions wide;
  wide.knot_min_gap_m = 0.2;
  EXPECT_EQ(sb::fit_shaft_curve(d.s, d.points, d.use, wide).jump, Vec3::Zero());
  // The gap 3 samples from the end: too few beyond it for the second piece.
  Samples end = bent_shaft(1.32, 0.5);
  EXPECT_EQ(sb::fit_shaft_curve(end.s, end.points, end.use).jump, Vec3::Zero());
}

TEST(ShaftCurve, StraightPastTheFittedRange) {
  const Samples d = bent_shaft(0.66, 0.5);
  const ShaftCurve c = sb::fit_shaft_curve(d.s, d.points, d.use);
  ASSERT_NEAR(c.s_max, 1.4, 0.03);
  const Vec3 t = c.tangent(c.s_max);
  for (double past : {0.05, 0.2}) {
    EXPECT_LT((c.at(c.s_max + past) - (c.at(c.s_max) + past * t)).norm(), 1e-12);
    EXPECT_LT((c.at(c.s_min - past) - (c.at(c.s_min) - past * c.tangent(c.s_min))).norm(), 1e-12);
  }
  EXPECT_EQ(c.tangent(c.s_max + 1), t);
}

TEST(ShaftCurve, RobustRefitsTakeTheSlicesTheFirstFitLeftOutAndDropFarOnes) {
  // The first fit's points as RANSAC's quadratic leaves them at high bend: none past the hand's
  // gap for a while nor near the hosel, and one slice 30 mm off (a glove's points) among them.
  const double hand = 0.66, scale = 0.5;
  Samples d = bent_shaft(hand, scale);
  std::vector<std::uint32_t> first;
  std::size_t outlier = 0;
  for (std::uint32_t i = 0; i < d.s.size(); ++i) {
    if (std::abs(d.s[i] - 0.4) < 0.01) {
      d.points[i].y() += 0.030;
      outlier = i;
    }
    if ((d.s[i] > 0.88 && d.s[i] < 0.94) || d.s[i] > 1.26) continue;
    first.push_back(i);
  }
  ASSERT_GT(outlier, 0u);
  ShaftCurveOptions plain;
  plain.robust_scale_m = 0;
  const ShaftCurve robust = sb::fit_shaft_curve(d.s, d.points, first);
  const ShaftCurve only_first = sb::fit_shaft_curve(d.s, d.points, first, plain);
  const double robust_mm = max_error_mm(robust, hand, scale), first_mm = max_error_mm(only_first, hand, scale);
  std::printf("  the first fit's points with an outlier, max error: robust refits %.2f mm, that fit alone %.2f mm\n",
              robust_mm, first_mm);
  EXPECT_LT(robust_mm, 0.5) << "about the noise, the outlier left out";
  EXPECT_GT(first_mm, 2.0) << "the outlier pulls the plain fit and its range ends short";
  EXPECT_NEAR(robust.s_max, 1.4, 0.03) << "the hosel's slices are back in the range";
  EXPECT_NEAR(only_first.s_max, 1.25, 0.03);
  EXPECT_NEAR(robust.knot, hand, 0.013) << "the knot stays where the first fit put it";
}

}  // namespace
