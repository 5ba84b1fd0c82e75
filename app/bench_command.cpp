// The only file of the app that includes Open3D (as reconstruction/global_alignment.cpp is for
// the library): its ICP is a peer measured here, nowhere else.
#include "app/bench_command.h"

#include <nlohmann/json.hpp>
#include <open3d/geometry/PointCloud.h>
#include <open3d/geometry/TriangleMesh.h>
#include <open3d/pipelines/registration/Registration.h>
#include <open3d/pipelines/registration/TransformationEstimation.h>
#include <opencv2/imgproc.hpp>
#include <opencv2/video/tracking.hpp>

#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <memory>
#include <numbers>
#include <thread>

#include "fem_gpu/bend_solver.h"
#include "fem_gpu/corotational_gpu.h"
#include "fem_gpu/synthetic_frames.h"
#include "geometry/files.h"
#include "geometry/stats.h"
#include "pipeline/frame_pipeline.h"
#include "runtime/context.h"
#include "stick_template/procedural.h"
#include "synth/synthesize.h"

namespace sb::app {

namespace fs = std::filesystem;
using nlohmann::json;
using Clock = std::chrono::steady_clock;

namespace {

// The reference system (the lab's FEM-in-the-loop fit on an i7-6700): what the pipeline replaces.
constexpr double kReferenceBendStepMs = 87000;
constexpr double kReferenceFrameMs = 100000;

// Nearest-rank percentile of `v` (q in [0, 1]); 0 for none.
double percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  const auto rank = static_cast<std::size_t>(std::ceil(q * static_cast<double>(v.size())));
  return v[std::clamp<std::size_t>(rank, 1, v.size()) - 1];
}

double peak_memory_mib() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return static_cast<double>(usage.ru_maxrss) / 1024.0;  // Linux: KiB
}

cv::Mat mono(const cv::Mat& image) {
  if (image.channels() == 1) return image;
  cv::Mat grey;
  cv::cvtColor(image, grey, cv::COLOR_BGR2GRAY);
  return grey;
}

struct BackendRun {
  Backend backend = Backend::cpu;
  std::string device = "cpu", bend_solver;
  int measured = 0, failed = 0;
  std::vector<std::string> failures;
  std::map<std::string, std::vector<double>> ms, gpu_ms;  // per stage, measured frames only
  std::map<std::string, std::vector<double>> counters;    // kCounterNames, tracked measured frames
  FrameResult last;                                        // the last good measured frame
};

// The pipeline over frames [0, warmup + measured) as `process` runs it (each frame from the last
// good one); the first `warmup` frames fill pipelines and caches and are not counted.
BackendRun run_backend(const LoadedFrames& frames, const StickTemplate& stick, Backend backend, gpu::Context* context,
                       int warmup) {
  BackendRun run;
  run.backend = backend;
  if (context) run.device = context->device_name();
  FramePipeline pipeline(stick, frames.shot.calibration, backend, context);
  run.bend_solver = pipeline.bend_solver_name();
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
    if (r.ok && k >= warmup) run.last = std::move(r);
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
  return {{"backend", to_string(run.backend)}, {"device", run.device},     {"bend_solver", run.bend_solver},
          {"measured_frames", run.measured},   {"failed_frames", run.failed}, {"failures", run.failures},
          {"stages", stages},                  {"counters", counters}};
}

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
    std::printf("%s on %s (bend solver %s): %d measured frames, %d failed\n", to_string(r.backend), r.device.c_str(),
                r.bend_solver.c_str(), r.measured, r.failed);
    for (const std::string& f : r.failures) std::printf("  %s\n", f.c_str());
  }
}

// Time of `f` over `repeats` runs: the median.
template <typename F>
double timed_median(int repeats, F&& f) {
  std::vector<double> t;
  for (int i = 0; i < repeats; ++i) {
    const auto start = Clock::now();
    f();
    t.push_back(ms_since(start));
  }
  return median(t);
}

// Inlier RMSE of `cloud` against `surface` at `pose` (template -> camera), point to surface, by
// the CPU reference: the one measure both ICPs are judged by (Open3D's own inlier_rmse is to
// the nearest target point, not the surface).
struct FitQuality {
  double fitness = 0, rmse_mm = 0;
};
FitQuality fit_quality(const TriangleMesh& surface, const std::vector<Vec3>& cloud, const RigidPose& pose,
                       double max_distance) {
  CpuSurfaceCorrespondence closest;
  closest.set_surface(surface);
  const CorrespondenceResult c = closest.run(cloud, pose);
  double sum = 0;
  std::size_t inliers = 0;
  for (const SurfacePoint& p : c.closest)
    if (p.triangle >= 0 && p.distance <= max_distance) {
      sum += p.distance * p.distance;
      ++inliers;
    }
  FitQuality q;
  if (!cloud.empty()) q.fitness = static_cast<double>(inliers) / static_cast<double>(cloud.size());
  if (inliers) q.rmse_mm = 1000 * std::sqrt(sum / static_cast<double>(inliers));
  return q;
}

// How far `pose` is from the identity: the move of `centre` (mm) and the turn (degrees).
json pose_error_json(const RigidPose& pose, const Vec3& centre) {
  const double angle = std::acos(std::clamp((pose.rotation.trace() - 1) / 2, -1.0, 1.0));
  return {{"translation_mm", 1000 * (pose.apply(centre) - centre).norm()},
          {"rotation_deg", angle * 180 / std::numbers::pi}};
}

Vec3 centroid(const std::vector<Vec3>& points) {
  Vec3 centre = Vec3::Zero();
  for (const Vec3& p : points) centre += p;
  return points.empty() ? centre : Vec3(centre / static_cast<double>(points.size()));
}

// Where the ICP peers start: 5 mm and 2 degrees off the fitted pose, turned about the cloud's
// centroid (about the camera it would move a stick 3 m away by 10 cm, out of ICP's reach).
RigidPose offset_pose(const std::vector<Vec3>& cloud) {
  const Vec3 centre = centroid(cloud);
  RigidPose pose;
  pose.rotation = Eigen::AngleAxisd(2 * std::numbers::pi / 180, Vec3(1, 1, 0).normalized()).toRotationMatrix();
  pose.translation = centre - pose.rotation * centre + Vec3(0.003, -0.004, 0.0);
  return pose;
}

// Our ICP (CPU, and GPU where there is a context) against Open3D's point-to-plane
// RegistrationICP: the last measured frame's kept cloud against the shape fitted to it, started
// from the same offset (5 mm and 2 degrees off the fitted pose), with the same distance cut-off
// and iteration cap.
json icp_peer(const BackendRun& cpu, const StickTemplate& stick, gpu::Context* context, int repeats) {
  const TriangleMesh surface{cpu.last.positions, stick.surface.triangles};
  const std::vector<Vec3>& cloud = cpu.last.cloud.points;
  const IcpOptions options = PipelineOptions{}.icp;
  const RigidPose start = offset_pose(cloud);
  json j = {{"points", cloud.size()},
            {"surface_vertices", surface.vertices.size()},
            {"start_offset", pose_error_json(start, centroid(cloud))},
            {"max_distance_m", options.max_distance},
            {"max_iterations", options.max_iterations},
            {"rmse_measure", "point to surface, inliers within max_distance_m (CPU reference)"}};
  const auto ours = [&](IcpStage& icp, const char* name) {
    icp.set_surface(surface);
    IcpResult r;
    const double ms = timed_median(repeats, [&] { r = icp.run(cloud, start); });
    const FitQuality q = fit_quality(surface, cloud, r.pose, options.max_distance);
    j[name] = {{"ms", ms},           {"iterations", r.iterations}, {"fitness", q.fitness}, {"rmse_mm", q.rmse_mm},
               {"ok", r.ok},         {"pose_error_to_fitted", pose_error_json(r.pose, centroid(cloud))}};
    if (r.gpu_ms) j[name]["gpu_ms"] = *r.gpu_ms;
  };
  CpuIcp cpu_icp(options);
  ours(cpu_icp, "ours_cpu");
  if (context) {
    GpuIcp gpu_icp(*context, options);
    ours(gpu_icp, "ours_gpu");
  }

  namespace reg = open3d::pipelines::registration;
  open3d::geometry::TriangleMesh mesh;
  mesh.vertices_ = surface.vertices;
  for (const Triangle& t : surface.triangles) mesh.triangles_.emplace_back(t[0], t[1], t[2]);
  mesh.ComputeVertexNormals();
  open3d::geometry::PointCloud target;  // the template's vertices with their normals
  target.points_ = mesh.vertices_;
  target.normals_ = mesh.vertex_normals_;
  open3d::geometry::PointCloud source;
  source.points_ = cloud;
  // Open3D moves the source (the cloud) onto the target: camera -> template, our pose inverted.
  reg::RegistrationResult r;
  const double ms = timed_median(repeats, [&] {
    r = reg::RegistrationICP(source, target, options.max_distance, start.inverse().matrix(),
                             reg::TransformationEstimationPointToPlane(),
                             reg::ICPConvergenceCriteria(1e-6, 1e-6, options.max_iterations));
  });
  const RigidPose pose = RigidPose::from_matrix(r.transformation_).inverse();
  const FitQuality q = fit_quality(surface, cloud, pose, options.max_distance);
  j["open3d"] = {{"ms", ms},
                 {"fitness", q.fitness},
                 {"rmse_mm", q.rmse_mm},
                 {"open3d_inlier_rmse_mm", 1000 * r.inlier_rmse_},
                 {"pose_error_to_fitted", pose_error_json(pose, centroid(cloud))}};
  return j;
}

// Our motion mask (CPU, GPU) against OpenCV's DIS optical flow (PRESET_FAST) on the last two
// measured left images: DIS gives more (a flow field) but a mask needs only |difference|.
json flow_peer(const LoadedFrames& frames, gpu::Context* context, int repeats) {
  const cv::Mat& previous = frames.left[frames.left.size() - 2];
  const cv::Mat& current = frames.left.back();
  json j = {{"width", current.cols}, {"height", current.rows}};
  CpuMotionMask cpu_mask;
  MotionMaskResult m;
  j["motion_mask_cpu_ms"] = timed_median(repeats, [&] { m = cpu_mask.run(previous, current); });
  if (context) {
    GpuMotionMask gpu_mask(*context);
    j["motion_mask_gpu_ms"] = timed_median(repeats, [&] { m = gpu_mask.run(previous, current); });
    if (m.gpu_ms) j["motion_mask_gpu_timestamp_ms"] = *m.gpu_ms;
  }
  const cv::Ptr<cv::DISOpticalFlow> dis = cv::DISOpticalFlow::create(cv::DISOpticalFlow::PRESET_FAST);
  cv::Mat flow;
  j["opencv_dis_fast_ms"] = timed_median(repeats, [&] { dis->calc(previous, current, flow); });
  return j;
}

// The bend step on one frame of the synthetic slap shot's beam model (its peak bend), from rest:
// the CPU reference (Eigen SimplicialLDLT inside Newton) against the GPU solver, capped at
// `gpu_iterations` linear iterations because on lavapipe it runs at seconds per thousand.
json fem_peer(const StickTemplate& stick, gpu::Context* context, int gpu_iterations) {
  const double angle = 8.0 * std::numbers::pi / 180;  // A-C, about the slap shot's peak
  const PipelineOptions defaults;
  const auto constraints = fem::synthetic_stick_frame(stick, angle, defaults.weights);
  fem::CpuBendSolver cpu(stick.volume, defaults.material, defaults.fem);
  const fem::SolveResult c = cpu.solve(constraints);
  json j = {{"bend_ac_deg", 8.0},
            {"vertices", stick.volume.vertices.size()},
            {"tets", stick.volume.tets.size()},
            {"cpu_ldlt", {{"ms", c.milliseconds}, {"outer_iterations", c.outer_iterations}, {"converged", c.converged}}}};
  if (!context) return j;
  fem::GpuSolveOptions options;
  options.max_iterations = gpu_iterations;
  fem::GpuCorotationalSolver gpu(*context, stick.volume, defaults.material, options);
  const fem::SolveResult g = gpu.solve(constraints);
  double d = 0;
  for (std::size_t v = 0; v < g.positions.size() && v < c.positions.size(); ++v)
    d = std::max(d, (g.positions[v] - c.positions[v]).norm());
  j["gpu"] = {{"solver", gpu.name()},
              {"ms", g.milliseconds},
              {"gpu_ms", g.gpu_milliseconds.value_or(0.0)},
              {"linear_iterations", g.linear_iterations},
              {"iteration_cap", gpu_iterations},
              {"relative_residual", g.relative_residual},
              {"converged", g.converged},
              {"max_difference_from_cpu_mm", 1000 * d}};
  return j;
}

// How cost grows: the pipeline per template size (the procedural stick remeshed to each target
// vertex count), and ICP alone per cloud size (every n-th point of the last measured frame's kept
// cloud, against the 2,200-vertex template's shape fitted to it).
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

LoadedFrames load_frames(const fs::path& shot_dir, int count) {
  LoadedFrames f{open_shot(shot_dir), {}, {}};
  if (count > static_cast<int>(f.shot.frames.size()))
    throw FileError(shot_dir, "has " + std::to_string(f.shot.frames.size()) + " frames, fewer than the " +
                                  std::to_string(count) + " asked for (lower --frames/--warmup)");
  for (int k = 0; k < count; ++k) {
    const StereoPair pair = read_stereo_pair(f.shot, k);
    f.left.push_back(mono(pair.left));
    f.right.push_back(pair.right);
  }
  return f;
}

StickTemplate shot_template(const fs::path& shot_dir) {
  const fs::path own = shot_dir / "truth" / "template";
  return fs::exists(own) ? load_template(own) : build_template(make_procedural_stick(StickParams{})).stick;
}

fs::path synthesize_temporary_shot(int frames, const std::string& what) {
  const fs::path dir = fs::temp_directory_path() / ("stickbend-" + what + "-" + std::to_string(::getpid()));
  fs::remove_all(dir);
  synth::SynthOptions options;
  options.frames = frames;
  options.samples_per_pixel = 1;
  std::printf("%s: synthesizing a %d-frame slap shot (1 sample per pixel) into %s\n", what.c_str(), frames,
              dir.string().c_str());
  std::fflush(stdout);
  synth::synthesize_shot(options, dir);
  return dir;
}

void add_bench_command(CLI::App& app, const std::string& device) {
  struct Args {
    std::string shot, backend = "both", json_path;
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
  cmd->add_flag("--no-peers", args->no_peers, "skip Open3D ICP, OpenCV DIS and the FEM peers");
  cmd->add_flag("--sweep", args->sweep,
                "also time the pipeline per template size (1k to 10k vertices) and ICP per cloud size");
  cmd->add_option("--json", args->json_path, "also write the results here (schema: benchmarks/README.md)");
  cmd->callback([args, &device] {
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
    if (args->backend != "gpu") runs.push_back(run_backend(frames, stick, Backend::cpu, nullptr, args->warmup));
    if (context) runs.push_back(run_backend(frames, stick, Backend::gpu, context.get(), args->warmup));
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
      if (cpu)
        peers["icp"] = icp_peer(*cpu, stick, context.get(), args->repeats);
      else
        std::printf("peer ICP skipped: needs a good measured frame on the cpu backend\n");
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
