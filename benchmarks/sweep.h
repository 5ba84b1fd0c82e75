// How cost grows with the template and the cloud (`bench --sweep`).
#pragma once

#include <nlohmann/json.hpp>

#include <vector>

#include "benchmarks/shot_frames.h"
#include "pipeline/frame_pipeline.h"

namespace sb::bench {

// The pipeline per template size (the procedural stick remeshed to each target vertex count),
// and ICP alone per cloud size (every n-th point of the last measured frame's kept cloud,
// against the 2,200-vertex template's shape fitted to it). Prints each row as it is measured
// (a sweep runs for minutes) and returns the bench JSON's `sweep` (benchmarks/README.md).
nlohmann::json sweep(const LoadedFrames& frames, const std::vector<Backend>& backends, gpu::Context* context,
                     int warmup, int repeats);

}  // namespace sb::bench
