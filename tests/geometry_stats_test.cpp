// geometry/stats.h (the median every stage and command reports with, the distance between two
// shapes) and geometry/philox.h.
#include "geometry/philox.h"
#include "geometry/stats.h"

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>
#include <vector>

namespace {

TEST(Median, MiddleValueOfAnOddCountInAnyOrder) {
  EXPECT_EQ(sb::median({3.0, -1.0, 2.0}), 2.0);
  EXPECT_EQ(sb::median({5.0}), 5.0);
}

TEST(Median, MeanOfTheTwoMiddleValuesOfAnEvenCount) {
  EXPECT_EQ(sb::median({4.0, 1.0, 3.0, 2.0}), 2.5);
  EXPECT_EQ(sb::median({7.0, 7.0, 1.0, 9.0}), 7.0);
  EXPECT_EQ(sb::median({-2.0, 6.0}), 2.0);
}

TEST(Median, NaNForNoValues) { EXPECT_TRUE(std::isnan(sb::median({}))); }

TEST(LargestDistance, OfTheFarthestPairAndRefusesShapesOfDifferentSizes) {
  const std::vector<sb::Vec3> a = {sb::Vec3(0, 0, 0), sb::Vec3(1, 0, 0), sb::Vec3(0, 1, 0)};
  const std::vector<sb::Vec3> b = {sb::Vec3(0, 0, 0.5), sb::Vec3(1, 3, 4), sb::Vec3(0, 1, 0)};
  EXPECT_DOUBLE_EQ(sb::largest_distance(a, b), 5.0);
  EXPECT_EQ(sb::largest_distance({}, {}), 0.0);
  EXPECT_THROW(sb::largest_distance(a, std::vector<sb::Vec3>(2)), std::invalid_argument);
}

}  // namespace

// Random123's published known answers for Philox4x32-10 (its kat_vectors): the rounds the host
// and the shaders (compute_shaders/philox.glsl, checked through the RANSAC parity tests) share.
TEST(Philox, KnownAnswers) {
  EXPECT_EQ(sb::philox4x32_10({0, 0, 0, 0}, {0, 0}), (sb::PhiloxCounter{0x6627e8d5, 0xe169c58d, 0xbc57ac4c, 0x9b00dbd8}));
  EXPECT_EQ(sb::philox4x32_10({0xffffffff, 0xffffffff, 0xffffffff, 0xffffffff}, {0xffffffff, 0xffffffff}),
            (sb::PhiloxCounter{0x408f276d, 0x41c83b0e, 0xa20bc7c6, 0x6d5451fd}));
  EXPECT_EQ(sb::philox4x32_10({0x243f6a88, 0x85a308d3, 0x13198a2e, 0x03707344}, {0xa4093822, 0x299f31d0}),
            (sb::PhiloxCounter{0xd16cfe09, 0x94fdcceb, 0x5001e420, 0x24126ea1}));
}
