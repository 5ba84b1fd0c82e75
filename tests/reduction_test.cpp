// The fixed-order sum: the GPU path against its CPU reference on the same input.
//
// Parity: both add in the same tree order in float, so the sums must be bitwise equal (lavapipe
// and desktop GPUs add in IEEE round-to-nearest; inputs here stay far from denormals).
// Accuracy against the exact (double) sum: a pairwise tree of depth d gives
// |sum - exact| <= d * u / (1 - d * u) * sum|x| with u = FLT_EPSILON / 2 (Higham, pairwise
// summation); the test allows d * FLT_EPSILON * sum|x|, twice u, which covers the 1/(1 - d u).
// Padding zeros add exactly, so d = passes * log2(workgroup size) bounds every element's path.
#include <gtest/gtest.h>

#include <bit>
#include <cfloat>
#include <cmath>
#include <iostream>
#include <random>

#include "reconstruction/fixed_order_sum.h"
#include "runtime_gpu_test.h"

namespace sb {
namespace {

using FixedOrderSumGpu = gpu::testing::GpuTest;

std::vector<float> random_floats(std::size_t n, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> dist(-1.0f, 1.0f);
  std::vector<float> v(n);
  for (float& x : v) x = dist(rng);
  return v;
}

void expect_parity(FixedOrderSumStage& cpu, FixedOrderSumStage& gpu, std::uint32_t wg, const std::vector<float>& x) {
  const FixedOrderSumResult c = cpu.run(x);
  const FixedOrderSumResult g = gpu.run(x);
  EXPECT_EQ(std::bit_cast<std::uint32_t>(g.sum), std::bit_cast<std::uint32_t>(c.sum))
      << "n=" << x.size() << " gpu " << g.sum << " cpu " << c.sum;
  EXPECT_EQ(g.passes, c.passes);
  double exact = 0.0;
  double magnitude = 0.0;
  for (const float v : x) {
    exact += v;
    magnitude += std::abs(v);
  }
  const double depth = g.passes * std::log2(static_cast<double>(wg));
  EXPECT_LE(std::abs(g.sum - exact), depth * FLT_EPSILON * magnitude) << "n=" << x.size();
}

TEST_F(FixedOrderSumGpu, MatchesCpuTreeOnOddSizes) {
  const FixedOrderSumOptions options{.workgroup_size = 64};
  CpuFixedOrderSum cpu(options);
  GpuFixedOrderSum gpu(context(), options);  // one object: buffers are reused and regrown
  for (const std::size_t n : {1, 2, 3, 63, 64, 65, 4095, 4097, 100'003, 1'000'003}) {
    expect_parity(cpu, gpu, options.workgroup_size, random_floats(n, static_cast<unsigned>(n)));
  }
}

TEST_F(FixedOrderSumGpu, OfNothingIsZeroAndOfOneIsItself) {
  CpuFixedOrderSum cpu;
  GpuFixedOrderSum gpu(context());
  for (FixedOrderSumStage* stage : {static_cast<FixedOrderSumStage*>(&cpu), static_cast<FixedOrderSumStage*>(&gpu)}) {
    const FixedOrderSumResult empty = stage->run({});
    EXPECT_EQ(empty.sum, 0.0f);
    EXPECT_EQ(empty.passes, 0u);
    const std::vector<float> one = {-1.25f};
    EXPECT_EQ(stage->run(one).sum, -1.25f);
  }
}

TEST_F(FixedOrderSumGpu, SplitsTheGridBeyond65535Workgroups) {
  // Workgroup size 8: the first pass has 75,000 workgroups, 7 passes in one submit.
  const FixedOrderSumOptions options{.workgroup_size = 8};
  CpuFixedOrderSum cpu(options);
  GpuFixedOrderSum gpu(context(), options);
  expect_parity(cpu, gpu, options.workgroup_size, random_floats(600'000, 7));
}

TEST_F(FixedOrderSumGpu, IsBitwiseRepeatableAndTimed) {
  const std::vector<float> x = random_floats(1 << 22, 42);
  CpuFixedOrderSum cpu;
  GpuFixedOrderSum gpu(context());
  const FixedOrderSumResult first = gpu.run(x);
  const FixedOrderSumResult second = gpu.run(x);
  EXPECT_EQ(std::bit_cast<std::uint32_t>(first.sum), std::bit_cast<std::uint32_t>(second.sum));
  const FixedOrderSumResult reference = cpu.run(x);
  EXPECT_EQ(std::bit_cast<std::uint32_t>(first.sum), std::bit_cast<std::uint32_t>(reference.sum));
  if (context().device().timestamps) {
    ASSERT_TRUE(second.gpu_ms.has_value());
    EXPECT_GT(*second.gpu_ms, 0.0);
  }
  std::cout << "fixed-order sum of " << x.size() << " floats on " << context().device_name() << ": GPU "
            << second.gpu_ms.value_or(-1.0) << " ms dispatches (" << second.wall_ms << " ms with transfers), CPU "
            << reference.wall_ms << " ms\n";
}

TEST(FixedOrderSum, RejectsWorkgroupSizesThatAreNotPowersOfTwo) {
  EXPECT_THROW(CpuFixedOrderSum({.workgroup_size = 48}), std::invalid_argument);
  EXPECT_THROW(CpuFixedOrderSum({.workgroup_size = 0}), std::invalid_argument);
}

}  // namespace
}  // namespace sb
