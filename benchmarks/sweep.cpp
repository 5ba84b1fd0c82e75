#include "benchmarks/sweep.h"

#include <cstdio>
#include <memory>

#include "benchmarks/backend_run.h"
#include "benchmarks/peers.h"
#include "benchmarks/stats.h"
#include "stick_template/procedural.h"

namespace sb::bench {

using nlohmann::json;

json sweep(const LoadedFrames& frames, const std::vector<Backend>& backends, gpu::Context* context, int warmup,
           int repeats) {
  json j = {{"templates", json::array()}, {"clouds", json::array()}};
  const std::vector<std::string> stages = {"icp", "prune", "medial_axis", "curve", "fem", "total"};
  std::printf("sweep over template size (median ms per frame):\n%-8s %8s %7s", "backend", "vertices", "tets");
  for (const std::string& stage : stages) std::printf(" %12s", stage.c_str());
  std::printf("\n");
  BackendRun for_clouds;
  StickTemplate cloud_stick;
  for (const int target : {1000, 2200, 5000, 10000}) {
    TemplateOptions options;
    options.remesh.target_vertices = target;
    StickTemplate stick;
    try {
      stick = build_template(make_procedural_stick(StickParams{}), options).stick;
    } catch (const std::exception& e) {
      // One size the template builder or the solver cannot take must not lose the others.
      std::printf("%-8s %8d  template failed: %s\n", "-", target, e.what());
      j["templates"].push_back({{"target_vertices", target}, {"error", e.what()}});
      continue;
    }
    for (const Backend backend : backends) {
      BackendRun run;
      try {
        run = run_backend(frames, stick, backend, backend == Backend::gpu ? context : nullptr, warmup);
      } catch (const std::exception& e) {
        std::printf("%-8s %8zu  failed: %s\n", to_string(backend), stick.surface.vertices.size(), e.what());
        j["templates"].push_back({{"backend", to_string(backend)}, {"target_vertices", target},
                                  {"vertices", stick.surface.vertices.size()}, {"error", e.what()}});
        continue;
      }
      json row = {{"backend", to_string(backend)}, {"target_vertices", target},
                  {"vertices", stick.surface.vertices.size()}, {"tets", stick.volume.tets.size()},
                  {"failed_frames", run.failed}, {"median_ms", json::object()}};
      std::printf("%-8s %8zu %7zu", to_string(backend), stick.surface.vertices.size(), stick.volume.tets.size());
      for (const std::string& stage : stages) {
        const auto it = run.ms.find(stage);
        const double ms = it == run.ms.end() ? 0 : median(it->second);
        row["median_ms"][stage] = ms;
        std::printf(" %12.1f", ms);
      }
      std::printf("%s\n", run.failed ? "  (some frames failed)" : "");
      std::fflush(stdout);
      j["templates"].push_back(row);
      if (target == 2200 && backend == Backend::cpu && !run.last.positions.empty()) {
        for_clouds = std::move(run);
        cloud_stick = stick;
      }
    }
  }
  if (for_clouds.last.positions.empty()) return j;
  const TriangleMesh surface{for_clouds.last.positions, cloud_stick.surface.triangles};
  const std::vector<Vec3>& cloud = for_clouds.last.cloud.points;
  const IcpOptions options = PipelineOptions{}.icp;
  const RigidPose start = offset_pose(cloud);
  std::printf("sweep over cloud size (ICP alone, median ms):\n%8s %10s%s\n", "points", "cpu",
              context ? "        gpu" : "");
  CpuIcp cpu_icp(options);
  cpu_icp.set_surface(surface);
  std::unique_ptr<GpuIcp> gpu_icp;
  if (context) {
    gpu_icp = std::make_unique<GpuIcp>(*context, options);
    gpu_icp->set_surface(surface);
  }
  for (const std::size_t every : {8u, 4u, 2u, 1u}) {
    std::vector<Vec3> points;
    for (std::size_t i = 0; i < cloud.size(); i += every) points.push_back(cloud[i]);
    json row = {{"points", points.size()}};
    row["cpu_ms"] = timed_median(repeats, [&] { cpu_icp.run(points, start); });
    std::printf("%8zu %10.2f", points.size(), row["cpu_ms"].get<double>());
    if (gpu_icp) {
      row["gpu_ms"] = timed_median(repeats, [&] { gpu_icp->run(points, start); });
      std::printf(" %10.2f", row["gpu_ms"].get<double>());
    }
    std::printf("\n");
    j["clouds"].push_back(row);
  }
  return j;
}

}  // namespace sb::bench
