#include "app/bench_command.h"

#include <nlohmann/json.hpp>

#include <cstdio>
#include <memory>
#include <thread>

#include "benchmarks/backend_run.h"
#include "benchmarks/peers.h"
#include "benchmarks/shot_frames.h"
#include "benchmarks/stats.h"
#include "benchmarks/sweep.h"
#include "geometry/files.h"
#include "runtime/context.h"

namespace sb::app {

namespace fs = std::filesystem;
using nlohmann::json;
using namespace sb::bench;

namespace {

// The reference system (the lab's FEM-in-the-loop fit on an i7-6700): what the pipeline replaces.
constexpr double kReferenceBendStepMs = 87000;
constexpr double kReferenceFrameMs = 100000;

void print_runs(const std::vector<BackendRun>& runs) {
  const BackendRun* cpu = nullptr;
  for (const BackendRun& r : runs)
    if (r.backend == Backend::cpu) cpu = &r;
  std::printf("%-17s", "stage (ms/frame)");
  for (const BackendRun& r : runs)
    std::printf(" %9s med %9s p90%s", to_string(r.backend), to_string(r.backend),
                r.backend == Backend::gpu ? "  gpu-ts med  gpu/cpu" : "");
  std::printf("\n");
  for (const std::string& stage : kStageNames) {
    bool any = false;
    for (const BackendRun& r : runs) any = any || r.ms.count(stage);
    if (!any) continue;
    std::printf("%-17s", stage.c_str());
    for (const BackendRun& r : runs) {
      const auto it = r.ms.find(stage);
      const double med = it == r.ms.end() ? 0 : median(it->second);
      std::printf(" %13.2f %13.2f", med, it == r.ms.end() ? 0 : percentile(it->second, 0.9));
      if (r.backend != Backend::gpu) continue;
      const auto g = r.gpu_ms.find(stage);
      if (g != r.gpu_ms.end())
        std::printf(" %11.2f", median(g->second));
      else
        std::printf(" %11s", "-");
      const auto c = cpu ? cpu->ms.find(stage) : r.ms.end();
      if (cpu && c != cpu->ms.end() && median(c->second) > 0)
        std::printf(" %8.2f", med / median(c->second));
      else
        std::printf(" %8s", "-");
    }
    std::printf("\n");
  }
  std::printf("%-17s", "per tracked frame");
  for (const BackendRun& r : runs) std::printf(" %9s med %9s p90", to_string(r.backend), to_string(r.backend));
  std::printf("\n");
  for (const std::string& name : kCounterNames) {
    std::printf("%-17s", name.c_str());
    for (const BackendRun& r : runs) {
      const auto it = r.counters.find(name);
      if (it == r.counters.end())
        std::printf(" %13s %13s", "-", "-");
      else
        std::printf(" %13.2f %13.2f", median(it->second), percentile(it->second, 0.9));
    }
    std::printf("\n");
  }
  for (const BackendRun& r : runs) {
    std::printf("%s on %s (stereo %s, bend solver %s): %d measured frames, %d failed\n", to_string(r.backend),
                r.device.c_str(), r.stereo.c_str(), r.bend_solver.c_str(), r.measured, r.failed);
    for (const std::string& f : r.failures) std::printf("  %s\n", f.c_str());
  }
}

void print_peers(const json& peers) {
  if (peers.contains("icp")) {
    const json& p = peers["icp"];
    std::printf("peer ICP (%zu points, start %.1f mm / %.1f deg off):\n", p["points"].get<std::size_t>(),
                p["start_offset"]["translation_mm"].get<double>(), p["start_offset"]["rotation_deg"].get<double>());
    for (const char* k : {"ours_cpu", "ours_gpu", "open3d"}) {
      if (!p.contains(k)) continue;
      const json& e = p[k];
      std::printf("  %-9s %9.2f ms  fitness %.3f  rmse %.3f mm  off fitted pose %.3f mm %.3f deg\n", k,
                  e["ms"].get<double>(), e["fitness"].get<double>(), e["rmse_mm"].get<double>(),
                  e["pose_error_to_fitted"]["translation_mm"].get<double>(),
                  e["pose_error_to_fitted"]["rotation_deg"].get<double>());
    }
  }
  if (peers.contains("stereo")) {
    const json& p = peers["stereo"];
    const json& g = p["region"];
    std::printf("peer stereo (frame %d, region %dx%d, %d of %d disparities):", p["frame"].get<int>(),
                g["width"].get<int>(), g["height"].get<int>(), g["disparities"].get<int>(),
                p["full_disparities"].get<int>());
    for (const char* key : {"sgbm_full", "sgbm_region", "sgm_cpu_region", "sgm_gpu_region", "sgm_gpu_full"})
      if (p.contains(key)) std::printf(" %s %.1f ms", key, p[key]["ms"].get<double>());
    std::printf("\n");
  }
  if (peers.contains("flow")) {
    const json& p = peers["flow"];
    std::printf("peer flow (%dx%d): motion mask cpu %.2f ms", p["width"].get<int>(), p["height"].get<int>(),
                p["motion_mask_cpu_ms"].get<double>());
    if (p.contains("motion_mask_gpu_ms")) std::printf(", gpu %.2f ms", p["motion_mask_gpu_ms"].get<double>());
    std::printf("; OpenCV DIS (fast) %.2f ms\n", p["opencv_dis_fast_ms"].get<double>());
  }
  if (peers.contains("fem")) {
    const json& p = peers["fem"];
    std::printf("peer FEM (one frame from rest, %zu vertices): CPU LDLT %.1f ms (%d Newton steps)",
                p["vertices"].get<std::size_t>(), p["cpu_ldlt"]["ms"].get<double>(),
                p["cpu_ldlt"]["outer_iterations"].get<int>());
    if (p.contains("gpu"))
      std::printf("; GPU %s %.1f ms, %d iterations (capped at %d), %.3f mm from CPU%s",
                  p["gpu"]["solver"].get<std::string>().c_str(), p["gpu"]["ms"].get<double>(),
                  p["gpu"]["linear_iterations"].get<int>(), p["gpu"]["iteration_cap"].get<int>(),
                  p["gpu"]["max_difference_from_cpu_mm"].get<double>(),
                  p["gpu"]["converged"].get<bool>() ? "" : " (not converged: capped)");
    std::printf("\n");
  }
}

}  // namespace

void add_bench_command(CLI::App& app, const std::string& device) {
  struct Args {
    std::string shot, backend = "both", json_path, stereo = "auto", bend_solver = "auto";
    int frames = 8, warmup = 2, repeats = 3, gpu_fem_iterations = 200;
    bool no_peers = false, sweep = false;
  };
  auto args = std::make_shared<Args>();
  CLI::App* cmd = app.add_subcommand("bench", "Time the frame pipeline stage by stage on each backend, with peers");
  cmd->add_option("SHOT", args->shot, "shot directory (default: a small synthetic slap shot made on the fly)")
      ->check(CLI::ExistingDirectory);
  cmd->add_option("--backend", args->backend, "cpu, gpu or both")
      ->check(CLI::IsMember({"cpu", "gpu", "both"}))
      ->capture_default_str();
  cmd->add_option("--frames", args->frames, "measured frames per backend")->check(CLI::Range(2, 10000))->capture_default_str();
  cmd->add_option("--warmup", args->warmup, "frames run first and not counted")->check(CLI::Range(0, 1000))->capture_default_str();
  cmd->add_option("--repeats", args->repeats, "runs of each peer measurement (median)")->check(CLI::Range(1, 100))->capture_default_str();
  cmd->add_option("--gpu-fem-iterations", args->gpu_fem_iterations, "cap on the GPU FEM peer's linear iterations")
      ->check(CLI::Range(1, 100000))
      ->capture_default_str();
  cmd->add_option("--stereo", args->stereo, "the backends' stereo: auto, sgbm or sgm (as for process)")
      ->check(CLI::IsMember({"auto", "sgbm", "sgm"}))
      ->capture_default_str();
  cmd->add_option("--bend-solver", args->bend_solver, "the gpu backend's bend step: auto, cpu or gpu (as for process)")
      ->check(CLI::IsMember({"auto", "cpu", "gpu"}))
      ->capture_default_str();
  cmd->add_flag("--no-peers", args->no_peers, "skip Open3D ICP, OpenCV DIS and the FEM peers");
  cmd->add_flag("--sweep", args->sweep,
                "also time the pipeline per template size (1k to 10k vertices) and ICP per cloud size");
  cmd->add_option("--json", args->json_path, "also write the results here (schema: benchmarks/README.md)");
  cmd->callback([args, &device] {
    if (!args->json_path.empty()) check_file_destination(args->json_path);  // before minutes of work
    const int count = args->warmup + args->frames;
    fs::path shot_dir = args->shot;
    const bool temporary = shot_dir.empty();
    if (temporary) shot_dir = synthesize_temporary_shot(count, "bench");
    const LoadedFrames frames = load_frames(shot_dir, count);
    const StickTemplate stick = shot_template(shot_dir);
    if (temporary) fs::remove_all(shot_dir);

    std::unique_ptr<gpu::Context> context;
    if (args->backend != "cpu") {
      gpu::DeviceOptions options;
      options.name_filter = device;
      try {
        context = gpu::Context::create(options);
      } catch (const gpu::NoDeviceError& e) {
        throw std::runtime_error(std::string(e.what()) + " (the cpu backend needs no GPU: --backend cpu)");
      }
    }
    std::printf("baseline: reference system (i7-6700): bend step %.0f ms, about %.0f ms per frame\n",
                kReferenceBendStepMs, kReferenceFrameMs);
    std::printf("shot %s: %dx%d, %d warm-up + %d measured frames, template %zu vertices\n",
                temporary ? "(synthetic)" : shot_dir.string().c_str(), frames.left.front().cols,
                frames.left.front().rows, args->warmup, args->frames, stick.surface.vertices.size());
    std::fflush(stdout);

    std::vector<BackendRun> runs;
    PipelineOptions pipeline_options;
    pipeline_options.stereo_method = stereo_method_from_string(args->stereo);
    pipeline_options.bend_solver = bend_solver_from_string(args->bend_solver);
    if (args->backend != "gpu")
      runs.push_back(run_backend(frames, stick, Backend::cpu, nullptr, args->warmup, pipeline_options));
    if (context) runs.push_back(run_backend(frames, stick, Backend::gpu, context.get(), args->warmup, pipeline_options));
    print_runs(runs);

    json j = {{"format", "stickbend-bench"},
              {"version", 1},
              {"shot", temporary ? "synthetic slapshot, 1 sample per pixel" : fs::absolute(shot_dir).string()},
              {"width", frames.left.front().cols},
              {"height", frames.left.front().rows},
              {"warmup_frames", args->warmup},
              {"measured_frames", args->frames},
              {"template_vertices", stick.surface.vertices.size()},
              {"device", context ? context->device_name() : "cpu"},
              {"hardware_threads", std::thread::hardware_concurrency()},
              {"reference", {{"system", "i7-6700"}, {"bend_step_ms", kReferenceBendStepMs}, {"frame_ms", kReferenceFrameMs}}},
              {"backends", json::array()}};
    for (const BackendRun& r : runs) {
      j["backends"].push_back(stage_json(r));
      const auto total = r.ms.find("total");
      if (total != r.ms.end() && median(total->second) > 0)
        std::printf("%s total %.1f ms per frame: %.0fx the reference's %.0f ms\n", to_string(r.backend),
                    median(total->second), kReferenceFrameMs / median(total->second), kReferenceFrameMs);
    }
    if (!args->no_peers) {
      json peers = json::object();
      const BackendRun* cpu = nullptr;
      for (const BackendRun& r : runs)
        if (r.backend == Backend::cpu && !r.last.positions.empty()) cpu = &r;
      if (cpu) {
        peers["icp"] = icp_peer(*cpu, stick, context.get(), args->repeats);
        peers["stereo"] = stereo_peer(*cpu, frames, context.get(), args->repeats);
      } else {
        std::printf("peers ICP and stereo skipped: need a good measured frame on the cpu backend\n");
      }
      peers["flow"] = flow_peer(frames, context.get(), args->repeats);
      peers["fem"] = fem_peer(stick, context.get(), args->gpu_fem_iterations);
      print_peers(peers);
      j["peers"] = peers;
    }
    if (args->sweep) {
      std::vector<Backend> backends;
      for (const BackendRun& r : runs) backends.push_back(r.backend);
      j["sweep"] = sweep(frames, backends, context.get(), args->warmup, args->repeats);
    }
    j["peak_memory_mib"] = peak_memory_mib();
    std::printf("peak memory %.0f MiB\n", j["peak_memory_mib"].get<double>());
    if (!args->json_path.empty()) {
      write_file_atomically(args->json_path, [&](std::ostream& out) { out << j.dump(1) << '\n'; }, false);
      std::printf("wrote %s\n", args->json_path.c_str());
    }
  });
}

}  // namespace sb::app
