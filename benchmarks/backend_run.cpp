#include "benchmarks/backend_run.h"

#include "benchmarks/stats.h"
#include "runtime/context.h"

namespace sb::bench {

using nlohmann::json;

BackendRun run_backend(const LoadedFrames& frames, const StickTemplate& stick, Backend backend, gpu::Context* context,
                       int warmup, const PipelineOptions& options) {
  BackendRun run;
  run.backend = backend;
  if (context) run.device = context->device_name();
  FramePipeline pipeline(stick, frames.shot.calibration, backend, context, options);
  run.bend_solver = pipeline.bend_solver_name();
  run.stereo = pipeline.stereo_name();
  Track track;
  const int count = static_cast<int>(frames.left.size());
  for (int k = 0; k < count; ++k) {
    const auto ku = static_cast<std::size_t>(k);
    const cv::Mat& neighbour = k > 0 ? frames.left[ku - 1] : frames.left[ku + 1];
    FrameResult r = pipeline.run(frames.left[ku], frames.right[ku], neighbour, track);
    if (k >= warmup) {
      ++run.measured;
      if (!r.ok) {
        ++run.failed;
        run.failures.push_back("frame " + std::to_string(k) + ": " + r.failure);
      } else {
        for (const auto& [stage, value] : r.ms) run.ms[stage].push_back(value);
        for (const auto& [stage, value] : r.gpu_ms) run.gpu_ms[stage].push_back(value);
        // Tracked frames only: a global alignment (first frame, lost track) is another workload.
        if (!r.global_alignment)
          for (const auto& [name, value] : r.gpu_counters) run.counters[name].push_back(value);
      }
    }
    track.advance(r);
    if (r.ok && k >= warmup) {
      run.last = std::move(r);
      run.last_frame = k;
    }
  }
  return run;
}

json stage_json(const BackendRun& run) {
  json stages = json::object();
  for (const std::string& stage : kStageNames) {
    const auto it = run.ms.find(stage);
    if (it == run.ms.end()) continue;
    json s = {{"median_ms", median(it->second)}, {"p90_ms", percentile(it->second, 0.9)}, {"frames", it->second.size()}};
    const auto g = run.gpu_ms.find(stage);
    if (g != run.gpu_ms.end())
      s["gpu"] = {{"median_ms", median(g->second)}, {"p90_ms", percentile(g->second, 0.9)}};
    stages[stage] = s;
  }
  json counters = json::object();
  for (const auto& [name, values] : run.counters)
    counters[name] = {{"median", median(values)}, {"p90", percentile(values, 0.9)}, {"frames", values.size()}};
  return {{"backend", to_string(run.backend)}, {"device", run.device},     {"bend_solver", run.bend_solver}, {"stereo", run.stereo},
          {"measured_frames", run.measured},   {"failed_frames", run.failed}, {"failures", run.failures},
          {"stages", stages},                  {"counters", counters}};
}

}  // namespace sb::bench
