// The per-frame GPU counters (FrameResult::gpu_counters, in report.json and the bench JSON)
// against a count taken where the calls reach the driver: a Vulkan layer of the tests'
// (tests/support/queue_counting_layer.cpp) wraps vkQueueSubmit, vkWaitForFences, vkCmdDispatch
// and vkAllocateMemory. A submission the runtime did not tally, or a tally without a submission,
// fails; so does a tracked frame that takes device memory from the driver.
#include <gtest/gtest.h>

#include <dlfcn.h>
#include <unistd.h>

#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <functional>
#include <string>
#include <iostream>

#include "capture/shot.h"
#include "pipeline/frame_pipeline.h"
#include "runtime_gpu_test.h"
#include "stick_template/stick_template.h"
#include "synth/synthesize.h"

namespace sb {
namespace {

namespace fs = std::filesystem;

struct LayerCounts {
  std::uint64_t submissions = 0, waits = 0, dispatches = 0, allocations = 0;
};

// The layer's counts, from the copy of the library the Vulkan loader opened.
LayerCounts layer_counts() {
  void* library = dlopen(STICKBEND_COUNTING_LAYER_LIBRARY, RTLD_NOW | RTLD_NOLOAD);
  if (!library) return {};
  using Counts = void (*)(std::uint64_t*, std::uint64_t*, std::uint64_t*, std::uint64_t*);
  const auto counts = reinterpret_cast<Counts>(dlsym(library, "stickbend_counting_layer_counts"));
  LayerCounts c;
  if (counts) counts(&c.submissions, &c.waits, &c.dispatches, &c.allocations);
  dlclose(library);
  return c;
}

class GpuCounters : public gpu::testing::GpuTest {
 protected:
  void SetUp() override {
    // Beside the validation layer, which the fixture enables too.
    setenv("VK_ADD_LAYER_PATH", STICKBEND_COUNTING_LAYER_DIR, 1);
    setenv("VK_INSTANCE_LAYERS", "VK_LAYER_STICKBEND_queue_counting", 1);
    GpuTest::SetUp();
  }
};

// Runs the gpu backend over the first frames of a synthetic rise and checks each frame's
// counters against the layer's; `per_tracked_frame` checks a tracked frame's submissions.
void expect_counted_frames(gpu::Context& context, const std::string& name, PipelineOptions options,
                           const std::function<void(const FrameResult&, std::uint64_t)>& per_tracked_frame) {
  void* loaded = dlopen(STICKBEND_COUNTING_LAYER_LIBRARY, RTLD_NOW | RTLD_NOLOAD);
  ASSERT_NE(loaded, nullptr) << "the loader did not load the counting layer from " STICKBEND_COUNTING_LAYER_DIR;
  dlclose(loaded);

  const fs::path dir = fs::path(STICKBEND_TEST_TMP) / (name + "_" + std::to_string(::getpid()));
  synth::SynthOptions o;
  o.frames = 4;
  o.peak_frame = 16;  // the first frames of the rise: one global alignment, then tracked frames
  o.seed = 7;
  o.samples_per_pixel = 1;
  synth::synthesize_shot(o, dir);
  const Shot shot = open_shot(dir);
  const StickTemplate stick = load_template(dir / "truth" / "template");
  const LayerCounts at_start = layer_counts();
  const std::uint64_t allocated_at_start = context.counters().memory_allocations;
  FramePipeline pipeline(stick, shot.calibration, Backend::gpu, &context, options);

  Track track;
  int tracked = 0;
  for (int k = 0; k < o.frames; ++k) {
    const StereoPair pair = read_stereo_pair(shot, k), neighbour = read_stereo_pair(shot, k > 0 ? k - 1 : k + 1);
    const LayerCounts before = layer_counts();
    const std::uint64_t allocated_before = context.counters().memory_allocations;
    const FrameResult r = pipeline.run(pair.left, pair.right, neighbour.left, track);
    const LayerCounts after = layer_counts();
    EXPECT_EQ(context.counters().memory_allocations - allocated_before, after.allocations - before.allocations)
        << "frame " << k;
    // The shot's buffers are made on its first frames, in the arena's few blocks; a tracked
    // frame after them asks the driver for no memory.
    if (k >= 2) {
      EXPECT_EQ(after.allocations - before.allocations, 0u) << "frame " << k;
    }
    ASSERT_TRUE(r.ok) << "frame " << k << ": " << r.failure;
    const auto counted = [&](const char* counter) { return static_cast<std::uint64_t>(r.gpu_counters.at(counter)); };
    EXPECT_EQ(counted("submissions"), after.submissions - before.submissions) << "frame " << k;
    EXPECT_EQ(counted("waits"), after.waits - before.waits) << "frame " << k;
    EXPECT_EQ(counted("dispatches"), after.dispatches - before.dispatches) << "frame " << k;
    EXPECT_GT(after.submissions - before.submissions, 0u) << "frame " << k;
    EXPECT_GT(r.gpu_counters.at("bytes_up"), 0.0);
    EXPECT_GT(r.gpu_counters.at("bytes_down"), 0.0);
    EXPECT_GT(r.gpu_counters.at("host_ms"), 0.0);
    EXPECT_LE(r.gpu_counters.at("host_ms"), r.ms.at("total"));
    if (!r.global_alignment) per_tracked_frame(r, after.submissions - before.submissions);
    std::cout << name << " frame " << k << (r.global_alignment ? " (global alignment)" : "") << ": "
              << after.submissions - before.submissions << " submissions, " << after.waits - before.waits
              << " waits, " << after.dispatches - before.dispatches << " dispatches, "
              << r.gpu_counters.at("bytes_up") / 1024 << " KiB up, " << r.gpu_counters.at("bytes_down") / 1024
              << " KiB down, " << after.allocations - before.allocations << " memory allocations, host " << r.gpu_counters.at("host_ms") << " ms of " << r.ms.at("total") << " ms\n";
    tracked += r.global_alignment ? 0 : 1;
    track.advance(r);
  }
  EXPECT_GE(tracked, 2);
  // The pipeline's buffers, all of them, in a few blocks that the layer saw allocated too.
  const std::uint64_t allocated = layer_counts().allocations - at_start.allocations;
  EXPECT_EQ(context.counters().memory_allocations - allocated_at_start, allocated);
  EXPECT_GT(allocated, 0u);
  EXPECT_LE(allocated, 8u);
  std::cout << name << ": " << allocated << " memory allocations in all\n";
  fs::remove_all(dir);
}

TEST_F(GpuCounters, EveryFrameCountsWhatReachesTheQueue) {
  // lavapipe's default bend step: the CPU reference, on the host.
  const PipelineOptions options;
  ASSERT_EQ(options.passes, 2);
  expect_counted_frames(context(), "gpu_counters", options, [](const FrameResult& r, std::uint64_t submissions) {
    // ICP's (the bend search and the first pass's pruning to curve in it), the second pass's
    // pruning to curve, the final alignment.
    EXPECT_EQ(submissions, 3u);
    // A tracked frame reads back bits (the kept points'), the medial slices and ICP's and
    // RANSAC's few numbers: under the 100 KB that issue 15 allows (the closest points came back
    // before, 64 bytes a moving point and pass: megabytes). Stereo here is SGBM on the host
    // (lavapipe), so no cloud comes back, and the motion mask is made on the host, which needs it.
    EXPECT_LE(r.gpu_counters.at("bytes_down"), 100.0 * 1024);
  });
}

// With the bend step on the device, a tracked frame's submissions are ICP's (with the bend
// search and the first pass's pruning to curve) and the bend steps', and no more: the first
// pass's bend step carries the second pass's pruning to curve (its offsets made on the device),
// the last one the final alignment.
TEST_F(GpuCounters, EachPassAndTheFinalAlignmentRideOnTheStageBefore) {
  PipelineOptions options;
  options.bend_solver = BendSolverChoice::gpu;
  ASSERT_EQ(options.passes, 2);
  expect_counted_frames(context(), "gpu_counters_bend", options, [&](const FrameResult& r, std::uint64_t submissions) {
    EXPECT_EQ(r.fem_cpu_fallbacks, 0);
    EXPECT_GT(r.final_fitness, 0.0);
    EXPECT_GT(r.medial_slices, 0u);
    EXPECT_EQ(submissions, static_cast<std::uint64_t>(1 + r.fem_iterations));
  });
}

}  // namespace
}  // namespace sb
