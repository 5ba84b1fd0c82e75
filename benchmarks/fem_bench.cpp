// fem_bench: the bend step's solvers on the ~2,200-vertex procedural stick template over a
// synthetic slap shot (the synth beam model, frames at the capture rate through the rise of the
// bend), each warm-started from its own previous frame. Prints, per solver, the median time per
// warm frame, iterations and the final residual, and for the GPU the largest difference from the
// CPU's shape; --json FILE writes the same. --ladder measures instead how close the GPU solver
// gets to the CPU on one frame after 16, 32, 64, ... iterations (up to --max-iterations).
#include "fem_gpu/corotational_gpu.h"
#include "fem_gpu/synthetic_frames.h"
#include "geometry/files.h"
#include "geometry/stats.h"
#include "runtime/context.h"
#include "stick_template/procedural.h"
#include "stick_template/stick_template.h"
#include "synth/stick_motion.h"

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cstdio>
#include <iostream>
#include <memory>
#include <numbers>

namespace {

using namespace sb;
using namespace sb::fem;

struct Frame {
  double bend_deg = 0.0;  // A-C angle the synthetic shot asks for
  std::vector<PositionConstraint> constraints;
};

struct FrameStats {
  double ms = 0.0;
  double gpu_ms = 0.0;  // NaN without timestamps or on the CPU
  int outer_iterations = 0;
  int linear_iterations = 0;
  double relative_residual = 0.0;
  bool converged = false;
  double difference_mm = 0.0;  // max |x - x_cpu| (GPU only)
};

std::vector<Frame> slapshot_frames(const StickTemplate& stick, int count, double fps,
                                   const StickConstraintWeights& weights) {
  const synth::ShotPreset preset = synth::shot_preset("slapshot");
  std::vector<Frame> frames;
  for (int i = 0; i < count; ++i) {
    const double angle = synth::bend_angle_ac_at(preset, -preset.rise_s + (i + 1) / fps);
    frames.push_back({angle * 180.0 / std::numbers::pi, synthetic_stick_frame(stick, angle, weights)});
  }
  return frames;
}

double max_difference_mm(const std::vector<Vec3>& a, const std::vector<Vec3>& b) { return 1e3 * largest_distance(a, b); }

// Runs the sequence warm-started frame to frame; `reference` (the CPU's shapes) fills the
// differences.
std::vector<FrameStats> run_sequence(BendSolver& solver, const std::vector<Frame>& frames,
                                     const std::vector<std::vector<Vec3>>* reference,
                                     std::vector<std::vector<Vec3>>* shapes) {
  std::vector<FrameStats> stats;
  std::vector<Vec3> previous;
  for (std::size_t i = 0; i < frames.size(); ++i) {
    const SolveResult r = solver.solve(frames[i].constraints, previous);
    FrameStats s{r.milliseconds, r.gpu_milliseconds.value_or(std::numeric_limits<double>::quiet_NaN()),
                 r.outer_iterations, r.linear_iterations, r.relative_residual, r.converged, 0.0};
    if (reference) s.difference_mm = max_difference_mm(r.positions, (*reference)[i]);
    stats.push_back(s);
    previous = r.positions;
    if (shapes) shapes->push_back(r.positions);
  }
  return stats;
}

nlohmann::json summarize(const std::string& name, const std::vector<FrameStats>& stats, bool gpu) {
  std::vector<double> ms, gpu_ms, outer, linear;
  double worst_mm = 0.0;
  bool all_converged = true;
  for (std::size_t i = 1; i < stats.size(); ++i) {  // frame 0 starts from rest
    ms.push_back(stats[i].ms);
    gpu_ms.push_back(stats[i].gpu_ms);
    outer.push_back(stats[i].outer_iterations);
    linear.push_back(stats[i].linear_iterations);
  }
  nlohmann::json frames = nlohmann::json::array();
  for (const FrameStats& s : stats) {
    worst_mm = std::max(worst_mm, s.difference_mm);
    all_converged = all_converged && s.converged;
    nlohmann::json f = {{"ms", s.ms}, {"outer_iterations", s.outer_iterations}, {"converged", s.converged}};
    if (gpu) {
      f["gpu_ms"] = s.gpu_ms;
      f["linear_iterations"] = s.linear_iterations;
      f["relative_residual"] = s.relative_residual;
      f["max_difference_from_cpu_mm"] = s.difference_mm;
    }
    frames.push_back(f);
  }
  nlohmann::json j = {{"solver", name},
                      {"median_ms_per_warm_frame", median(ms)},
                      {"median_outer_iterations", median(outer)},
                      {"first_frame_ms", stats.front().ms},
                      {"all_converged", all_converged},
                      {"frames", frames}};
  std::printf("%-14s median %8.1f ms/frame  outer %5.1f", name.c_str(), median(ms), median(outer));
  if (gpu) {
    j["median_gpu_ms_per_warm_frame"] = median(gpu_ms);
    j["median_linear_iterations"] = median(linear);
    j["final_relative_residual"] = stats.back().relative_residual;
    j["max_difference_from_cpu_mm"] = worst_mm;
    std::printf("  iterations %6.0f  GPU %8.1f ms  final residual %.2g  max |gpu - cpu| %.3f mm", median(linear),
                median(gpu_ms), stats.back().relative_residual, worst_mm);
  }
  std::printf("  first frame (from rest) %.1f ms%s\n", stats.front().ms, all_converged ? "" : "  NOT ALL CONVERGED");
  std::fflush(stdout);  // solvers take minutes on lavapipe: show each as it ends
  return j;
}

// How far the GPU is from the CPU on frame `k` after a fixed number of iterations (tolerances
// 0, so every run does all of them), warm-started from the CPU's frame k - 1 so that both start
// from the same shape; and the first count that lands within 0.1 mm.
nlohmann::json iteration_ladder(gpu::Context& context, const StickTemplate& stick, GpuSolveOptions options,
                                const std::vector<Frame>& frames, const std::vector<std::vector<Vec3>>& cpu_shapes,
                                std::size_t k) {
  const int max_iterations = options.max_iterations;
  options.tolerance = 0.0;
  options.step_tolerance_m = 0.0;
  GpuCorotationalSolver solver(context, stick.volume, Material{}, options);
  nlohmann::json rows = nlohmann::json::array();
  nlohmann::json within;
  // From 16: PCG with its coarse level gets there in tens of iterations.
  for (int iterations = 16; iterations <= max_iterations; iterations *= 2) {
    options.max_iterations = iterations;
    solver.set_options(options);
    const SolveResult r = solver.solve(frames[k].constraints, cpu_shapes[k - 1]);
    const double d = max_difference_mm(r.positions, cpu_shapes[k]);
    std::printf("  %-14s %5d iterations %9.1f ms  residual %.2g  max |gpu - cpu| %.3f mm\n", solver.name().c_str(),
                r.linear_iterations, r.milliseconds, r.relative_residual, d);
    const nlohmann::json row = {{"linear_iterations", r.linear_iterations}, {"ms", r.milliseconds},
                                {"relative_residual", r.relative_residual}, {"max_difference_from_cpu_mm", d}};
    rows.push_back(row);
    if (within.is_null() && d <= 0.1) within = row;
  }
  return {{"solver", solver.name()}, {"frame", k}, {"ladder", rows}, {"first_within_0_1_mm", within}};
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Bend-step benchmark: CPU reference and GPU solvers on the stick template over a synthetic shot"};
  int frames_count = 20, vertices = 2200;
  GpuSolveOptions gpu_options;
  double fps = 275.0;
  std::string template_dir, json_path, device;
  bool run_ladder = false;
  StickConstraintWeights weights;
  app.add_option("--frames", frames_count, "frames of the synthetic slap shot")->check(CLI::Range(2, 10000));
  app.add_option("--fps", fps, "capture rate (frames per second)")->check(CLI::PositiveNumber);
  app.add_option("--vertices", vertices, "template size, when built here (not with --template)")
      ->check(CLI::Range(kMinTargetVertices, kMaxTargetVertices));
  app.add_option("--template", template_dir, "a template bundle directory instead of the procedural stick");
  app.add_option("--line-weight", weights.line, "constraint strip stiffness per vertex (N/m)")->check(CLI::PositiveNumber);
  app.add_option("--blade-weight", weights.blade, "blade constraint stiffness per vertex (N/m)")->check(CLI::PositiveNumber);
  app.add_option("--device", device, "Vulkan device: a substring of its name");
  app.add_option("--max-iterations", gpu_options.max_iterations, "GPU linear iterations per frame at most")
      ->check(CLI::PositiveNumber);
  app.add_option("--coarse-aggregates", gpu_options.coarse_aggregates,
                 "aggregates of PCG's coarse level (0: block Jacobi alone)")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--step-tolerance", gpu_options.step_tolerance_m,
                 "PCG stops after --stall-iterations steps that move no vertex more than this (m; 0: off)")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--stall-iterations", gpu_options.stall_iterations, "see --step-tolerance")->check(CLI::PositiveNumber);
  app.add_option("--coarse-refactor-deg", gpu_options.coarse_refactor_deg,
                 "factor the coarse level again once two aggregates turned against each other by more (0: every frame)")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--iterations-per-submit", gpu_options.iterations_per_submit,
                 "PCG iterations recorded in one submission")
      ->check(CLI::PositiveNumber);
  app.add_option("--json", json_path, "also write the results as JSON to this file");
  app.add_flag("--ladder", run_ladder,
               "instead of the GPU sequence, the distance to the CPU on one frame after 16, 32, ... iterations");
  CLI11_PARSE(app, argc, argv);

  try {
    StickTemplate stick;
    if (template_dir.empty()) {
      TemplateOptions options;
      options.remesh.target_vertices = vertices;
      stick = build_template(make_procedural_stick({}), options).stick;
    } else {
      stick = load_template(template_dir);
    }
    const std::vector<Frame> frames = slapshot_frames(stick, frames_count, fps, weights);
    double peak_deg = 0.0;
    for (const Frame& f : frames) peak_deg = std::max(peak_deg, f.bend_deg);
    std::printf("template: %zu vertices, %zu tets; %d frames at %.0f fps, A-C bend %.1f deg first, %.1f peak, %.1f "
                "last; constraint strip of %zu vertices, %zu blade vertices\n",
                stick.volume.vertices.size(), stick.volume.tets.size(), frames_count, fps, frames.front().bend_deg,
                peak_deg, frames.back().bend_deg, stick.labels.constraint_strip.size(),
                stick.labels.blade_vertices.size());

    nlohmann::json out = {{"vertices", stick.volume.vertices.size()},
                          {"tets", stick.volume.tets.size()},
                          {"frames", frames_count},
                          {"fps", fps},
                          {"gpu_max_iterations", gpu_options.max_iterations},
                          {"coarse_aggregates", gpu_options.coarse_aggregates},
                          {"step_tolerance_m", gpu_options.step_tolerance_m},
                          {"stall_iterations", gpu_options.stall_iterations},
                          {"line_weight", weights.line},
                          {"blade_weight", weights.blade}};
    std::vector<std::vector<Vec3>> cpu_shapes;
    CpuBendSolver cpu(stick.volume, Material{});
    out["solvers"].push_back(summarize(cpu.name(), run_sequence(cpu, frames, nullptr, &cpu_shapes), false));

    std::unique_ptr<gpu::Context> context;
    try {
      gpu::DeviceOptions options;
      options.name_filter = device;
      context = gpu::Context::create(options);
    } catch (const gpu::NoDeviceError& e) {
      std::printf("no Vulkan device, GPU solvers skipped: %s\n", e.what());
    }
    if (context) {
      out["device"] = context->device_name();
      std::printf("device: %s\n", context->device_name().c_str());
      if (run_ladder) {
        const std::size_t k = frames.size() / 2;
        std::printf("iteration ladder on frame %zu (%.1f deg), warm-started from the CPU's frame %zu:\n", k,
                    frames[k].bend_deg, k - 1);
        out["ladder"].push_back(iteration_ladder(*context, stick, gpu_options, frames, cpu_shapes, k));
      } else {
        GpuCorotationalSolver solver(*context, stick.volume, Material{}, gpu_options);
        out["solvers"].push_back(summarize(solver.name(), run_sequence(solver, frames, &cpu_shapes, nullptr), true));
        out["solvers"].back()["coarse_factorizations"] = solver.coarse_factorizations();
        std::printf("  coarse level factored %d times over %d frames\n", solver.coarse_factorizations(), frames_count);
      }
    }
    if (!json_path.empty()) {
      write_file_atomically(json_path, [&](std::ostream& os) { os << out.dump(2) << "\n"; }, false);
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "fem_bench: %s\n", e.what());
    return 1;
  }
  return 0;
}
