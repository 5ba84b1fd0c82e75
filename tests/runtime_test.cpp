// The Vulkan compute runtime: devices, buffers, pipelines, batches and timestamps, on whatever
// device the machine has (lavapipe in CI), always under validation.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdlib>
#include <numeric>

#include "compute_shaders/testing/test_affine.h"
#include "compute_shaders/testing/test_count_writes.h"
#include "embedded_shaders.h"
#include "runtime/batch.h"
#include "runtime/buffer.h"
#include "runtime/pipeline.h"
#include "runtime_gpu_test.h"

namespace sb::gpu {
namespace {

using RuntimeGpu = testing::GpuTest;
using RuntimeTransfers = testing::GpuTransferTest;

ComputePipeline affine_pipeline(Context& ctx, std::uint32_t workgroup_size = 64) {
  return ComputePipeline(ctx, {shaders::test_affine(), 2, sizeof(TestAffinePush), workgroup_size});
}

std::vector<float> iota_floats(std::size_t n) {
  std::vector<float> v(n);
  std::iota(v.begin(), v.end(), 0.0f);
  return v;
}

TEST(RuntimeGrid, SplitsIntoRowsOfAtMostTheAxisLimit) {
  EXPECT_EQ(grid_for(0, 65535).x, 0u);
  EXPECT_EQ(grid_for(1, 65535).x, 1u);
  EXPECT_EQ(grid_for(1, 65535).y, 1u);
  EXPECT_EQ(grid_for(65535, 65535).y, 1u);
  const Grid g = grid_for(65536, 65535);
  EXPECT_EQ(g.x, 65535u);
  EXPECT_EQ(g.y, 2u);
  EXPECT_THROW(grid_for(std::uint64_t{65535} * 65535 + 1, 65535), std::invalid_argument);
}

TEST(RuntimeDevices, ListingNeverThrows) {
  for (const DeviceInfo& d : list_devices()) {
    EXPECT_FALSE(d.name.empty());
    if (d.usable) {
      EXPECT_GE(d.max_workgroup_count[0], 65535u) << d.name;
    }
  }
}

TEST_P(RuntimeTransfers, BufferRoundTripsAnySizeAndOffset) {
  if (GetParam()) {
    EXPECT_TRUE(Buffer(context(), 16).staged());
  }
  // Sizes and offsets that are not multiples of nonCoherentAtomSize (force_flush has
  // validation check the widened flush ranges).
  for (const std::size_t size : {std::size_t{1}, std::size_t{3}, std::size_t{67}, std::size_t{1'000'003}}) {
    Buffer buffer(context(), size);
    std::vector<std::byte> data(size);
    for (std::size_t i = 0; i < size; ++i) data[i] = static_cast<std::byte>((i * 131 + 7) % 251);
    buffer.upload(data);
    std::vector<std::byte> back(size);
    buffer.download(back);
    EXPECT_EQ(back, data) << size << " bytes";
    if (size > 2) {
      const std::vector<std::byte> patch(size - 2, std::byte{0xAB});
      buffer.upload(patch, 1);
      std::copy(patch.begin(), patch.end(), data.begin() + 1);
      std::vector<std::byte> middle(size - 1);
      buffer.download(middle, 1);
      EXPECT_TRUE(std::equal(middle.begin(), middle.end(), data.begin() + 1)) << size << " bytes at offset 1";
    }
  }
  Buffer empty(context(), 0);
  EXPECT_EQ(empty.size_bytes(), 0u);
  EXPECT_NO_THROW(empty.upload(std::span<const std::byte>()));
  EXPECT_THROW(empty.upload(std::vector<std::byte>(1)), std::out_of_range);
}

// Buffers share a few large blocks of device memory (runtime/memory_arena.h): hundreds of
// them make one vkAllocateMemory per memory type, each keeps its own bytes (with force_flush,
// validation checks that the widened flush ranges stay inside the block), a freed range is
// taken again, and a buffer of over a quarter block gets, and gives back, a block of its own.
TEST_P(RuntimeTransfers, BuffersShareAFewBlocksOfMemoryAndKeepTheirOwnBytes) {
  const std::uint64_t before = context().counters().memory_allocations;
  const auto pattern = [](std::size_t k, std::size_t size) {
    std::vector<std::byte> data(size);
    for (std::size_t i = 0; i < size; ++i) data[i] = static_cast<std::byte>((k * 37 + i * 11 + 1) % 253);
    return data;
  };
  std::vector<Buffer> buffers;
  std::vector<std::size_t> sizes;
  for (std::size_t k = 0; k < 300; ++k) {
    sizes.push_back(1 + (k * 997) % 5000);
    buffers.emplace_back(context(), sizes.back());
    buffers.back().upload(pattern(k, sizes.back()));
  }
  // One block for the buffers, and one for their staging copies where transfers are staged.
  EXPECT_LE(context().counters().memory_allocations - before, GetParam() ? 2u : 1u);
  const auto expect_own_bytes = [&] {
    for (std::size_t k = 0; k < buffers.size(); ++k) {
      std::vector<std::byte> back(sizes[k]);
      buffers[k].download(back);
      ASSERT_EQ(back, pattern(k, sizes[k])) << "buffer " << k << " of " << sizes[k] << " bytes";
    }
  };
  expect_own_bytes();
  // Every other buffer replaced by one of another size: into the ranges the old ones left.
  const std::uint64_t refill = context().counters().memory_allocations;
  for (std::size_t k = 0; k < buffers.size(); k += 2) {
    sizes[k] = 1 + (k * 131) % 4000;
    buffers[k] = Buffer(context(), sizes[k]);
    buffers[k].upload(pattern(k, sizes[k]));
  }
  EXPECT_EQ(context().counters().memory_allocations, refill);
  expect_own_bytes();

  const std::size_t large = 24u << 20;
  const std::uint64_t before_large = context().counters().memory_allocations;
  for (int round = 0; round < 2; ++round) {
    Buffer big(context(), large);
    const std::vector<std::byte> tail = pattern(99, 4096);
    big.upload(tail, large - tail.size());
    std::vector<std::byte> back(tail.size());
    big.download(back, large - tail.size());
    EXPECT_EQ(back, tail);
  }
  // Its own block each time (given back in between), and its staging copy's.
  EXPECT_EQ(context().counters().memory_allocations - before_large, GetParam() ? 4u : 2u);
  expect_own_bytes();
}

TEST_P(RuntimeTransfers, ChainedDispatchesInOneSubmitSeeEachOthersWrites) {
  // A -> B -> A -> B -> A, each with its own push constants; exact in float (small integers).
  const std::size_t n = 100'003;
  Buffer a(context(), n * sizeof(float));
  Buffer b(context(), n * sizeof(float));
  a.upload<float>(iota_floats(n));
  const ComputePipeline affine = affine_pipeline(context());
  const auto count = static_cast<std::uint32_t>(n);
  const std::array<TestAffinePush, 4> steps = {{{count, 2.0f, 1.0f}, {count, 1.0f, -3.0f}, {count, 3.0f, 0.0f}, {count, 1.0f, 5.0f}}};
  Batch batch(context());
  for (std::size_t k = 0; k < steps.size(); ++k) {
    Buffer& src = k % 2 == 0 ? a : b;
    Buffer& dst = k % 2 == 0 ? b : a;
    batch.dispatch_1d(affine, {src, dst}, steps[k], count, "step " + std::to_string(k));
  }
  const BatchTimings timings = batch.submit();
  EXPECT_EQ(timings.dispatches.size(), 4u);
  const std::vector<float> out = a.download<float>(n);
  for (std::size_t i = 0; i < n; i += 997) {
    const float x = static_cast<float>(i);
    ASSERT_EQ(out[i], ((x * 2 + 1) - 3) * 3 + 5) << i;
  }
  EXPECT_EQ(out[n - 1], ((static_cast<float>(n - 1) * 2 + 1) - 3) * 3 + 5);
}

// A stage's round trip in one submission on either transfer path: uploads before the
// dispatches, downloads after, and the counters say what happened (one submission, one wait,
// the bytes each way). The descriptor set written for the first submission serves the second.
TEST_P(RuntimeTransfers, UploadDispatchDownloadInOneSubmission) {
  const std::size_t n = 10'007;
  Buffer src(context(), n * sizeof(float));
  Buffer dst(context(), n * sizeof(float));
  const ComputePipeline affine = affine_pipeline(context());
  const auto count = static_cast<std::uint32_t>(n);
  for (const float scale : {2.0f, -3.0f}) {
    std::vector<float> out(n - 1);
    const GpuCounters before = context().counters();
    Batch(context())
        .upload<float>(src, iota_floats(n))
        .dispatch_1d(affine, {src, dst}, TestAffinePush{count, scale, 1.0f}, count, "affine")
        .download(dst, out, 1)
        .submit();
    const GpuCounters c = context().counters() - before;
    EXPECT_EQ(c.submissions, 1u);
    EXPECT_EQ(c.waits, 1u);
    EXPECT_EQ(c.dispatches, 1u);
    EXPECT_EQ(c.bytes_up, n * sizeof(float));
    EXPECT_EQ(c.bytes_down, (n - 1) * sizeof(float));
    for (std::size_t i = 0; i + 1 < n; ++i) ASSERT_EQ(out[i], static_cast<float>(i + 1) * scale + 1.0f) << i;
  }
  std::vector<float> too_far(2);
  EXPECT_THROW(Batch(context()).download(dst, too_far, n - 1), std::out_of_range);
}

TEST_F(RuntimeGpu, PushConstantsReachTheShader) {
  const std::size_t n = 37;  // fewer than one workgroup: the bounds check matters
  Buffer src(context(), n * sizeof(float));
  Buffer out1(context(), n * sizeof(float));
  Buffer out2(context(), n * sizeof(float));
  src.upload<float>(iota_floats(n));
  const ComputePipeline affine = affine_pipeline(context());
  Batch(context())
      .dispatch_1d(affine, {src, out1}, TestAffinePush{n, 0.5f, 100.0f}, n, "first")
      .dispatch_1d(affine, {src, out2}, TestAffinePush{n - 1, -4.0f, 0.25f}, n - 1, "second")
      .submit();
  const std::vector<float> a = out1.download<float>(n);
  const std::vector<float> b = out2.download<float>(n - 1);
  for (std::size_t i = 0; i < n; ++i) EXPECT_EQ(a[i], static_cast<float>(i) * 0.5f + 100.0f) << i;
  for (std::size_t i = 0; i + 1 < n; ++i) EXPECT_EQ(b[i], static_cast<float>(i) * -4.0f + 0.25f) << i;
}

TEST_F(RuntimeGpu, GridSplitWritesEveryElementExactlyOnce) {
  // Workgroup size 8: 67,078 workgroups, more than the 65,535 one axis may hold.
  const std::uint32_t wg = 8;
  const std::uint32_t n = 65535 * wg + 12'345;
  Buffer writes(context(), n * sizeof(std::uint32_t));
  writes.upload<std::uint32_t>(std::vector<std::uint32_t>(n, 0));
  const ComputePipeline count(context(), {shaders::test_count_writes(), 1, sizeof(TestCountPush), wg});
  Batch(context()).dispatch_1d(count, {writes}, TestCountPush{n}, n, "count").submit();
  const std::vector<std::uint32_t> out = writes.download<std::uint32_t>(n);
  const auto wrong = std::find_if(out.begin(), out.end(), [](std::uint32_t c) { return c != 1; });
  EXPECT_EQ(wrong, out.end()) << "element " << (wrong - out.begin()) << " written " << (wrong == out.end() ? 0 : *wrong)
                              << " times";
}

TEST_F(RuntimeGpu, TimestampsArePositiveAndOrdered) {
  if (!context().device().timestamps) GTEST_SKIP() << context().device_name() << " has no compute timestamps";
  const std::size_t n = 1 << 20;
  Buffer a(context(), n * sizeof(float));
  Buffer b(context(), n * sizeof(float));
  a.upload<float>(iota_floats(n));
  const ComputePipeline affine = affine_pipeline(context());
  const auto count = static_cast<std::uint32_t>(n);
  Batch batch(context());
  for (int k = 0; k < 3; ++k) batch.dispatch_1d(affine, {k % 2 ? b : a, k % 2 ? a : b}, TestAffinePush{count, 1, 1}, count, "d");
  const BatchTimings t = batch.submit();
  ASSERT_TRUE(t.gpu_timestamps);
  ASSERT_EQ(t.dispatches.size(), 3u);
  double previous_end = 0.0;
  for (const DispatchTiming& d : t.dispatches) {
    EXPECT_GT(d.gpu_ms(), 0.0);
    EXPECT_GE(d.start_ms, previous_end);
    previous_end = d.end_ms;
  }
  EXPECT_LE(t.total_gpu_ms(), t.wall_ms);
}

TEST_F(RuntimeGpu, DispatchChecksBuffersAndPushConstants) {
  Buffer a(context(), 16);
  const ComputePipeline affine = affine_pipeline(context());
  Batch batch(context());
  EXPECT_THROW(batch.dispatch_1d(affine, {a}, TestAffinePush{4, 1, 0}, 4, "one buffer"), std::invalid_argument);
  EXPECT_THROW(batch.dispatch_1d(affine, {a, a}, TestCountPush{4}, 4, "wrong push"), std::invalid_argument);
  EXPECT_THROW(affine_pipeline(context(), context().device().max_workgroup_invocations + 1), std::invalid_argument);
}

TEST_F(RuntimeGpu, SelectsDeviceByCaseInsensitiveNameSubstring) {
  std::string upper = context().device_name();
  std::transform(upper.begin(), upper.end(), upper.begin(), [](unsigned char c) { return static_cast<char>(std::toupper(c)); });
  const auto again = Context::create({.name_filter = upper});
  EXPECT_EQ(again->device_name(), context().device_name());
}

TEST_F(RuntimeGpu, SelectsLavapipeByName) {
  const auto devices = list_devices();
  if (std::none_of(devices.begin(), devices.end(), [](const DeviceInfo& d) { return d.name.find("llvmpipe") != std::string::npos; })) {
    GTEST_SKIP() << "lavapipe is not installed";
  }
  const auto lavapipe = Context::create({.name_filter = "llvmpipe"});
  EXPECT_NE(lavapipe->device_name().find("llvmpipe"), std::string::npos);
  EXPECT_EQ(lavapipe->device().type, "cpu");
}

TEST_F(RuntimeGpu, NonMatchingNameIsAClearError) {
  try {
    Context::create({.name_filter = "no-such-gpu-42"});
    FAIL() << "expected NoDeviceError";
  } catch (const NoDeviceError& e) {
    const std::string message = e.what();
    EXPECT_NE(message.find("no-such-gpu-42"), std::string::npos) << message;
    EXPECT_NE(message.find(context().device_name()), std::string::npos) << "should list the devices seen: " << message;
  }
}

TEST_F(RuntimeGpu, ValidationCountsDeliberateErrors) {
  // A pipeline layout whose push-constant range (4 bytes) is smaller than the shader's block
  // (12): invalid, caught at pipeline creation, and harmless since it is never dispatched.
  expect_validation_errors();
  const ComputePipeline bad(context(), {shaders::test_affine(), 2, 4, 64});
  EXPECT_GT(context().validation_error_count(), 0u);
}

INSTANTIATE_TEST_SUITE_P(Runtime, RuntimeTransfers, ::testing::Bool(), testing::transfer_name);

}  // namespace
}  // namespace sb::gpu
