// geometry/stats.h's median, the one every stage and command reports with.
#include "geometry/stats.h"

#include <gtest/gtest.h>

#include <cmath>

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

}  // namespace
