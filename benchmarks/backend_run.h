// The frame pipeline over loaded frames on one backend, as `process` runs it, with every
// measured frame's stage times and counters kept for the tables.
#pragma once

#include <nlohmann/json.hpp>

#include <map>
#include <string>
#include <vector>

#include "benchmarks/shot_frames.h"
#include "pipeline/frame_pipeline.h"

namespace sb::bench {

struct BackendRun {
  Backend backend = Backend::cpu;
  std::string device = "cpu", bend_solver, stereo;
  int measured = 0, failed = 0;
  std::vector<std::string> failures;
  std::map<std::string, std::vector<double>> ms, gpu_ms;  // per stage, measured frames only
  std::map<std::string, std::vector<double>> counters;    // kCounterNames, tracked measured frames
  FrameResult last;                                        // the last good measured frame
  int last_frame = -1;                                     // its index in the frames
};

// The pipeline over frames [0, warmup + measured) as `process` runs it (each frame from the last
// good one); the first `warmup` frames fill pipelines and caches and are not counted.
BackendRun run_backend(const LoadedFrames& frames, const StickTemplate& stick, Backend backend, gpu::Context* context,
                       int warmup, const PipelineOptions& options = {});

// One entry of the bench JSON's `backends[]` (benchmarks/README.md).
nlohmann::json stage_json(const BackendRun& run);

}  // namespace sb::bench
