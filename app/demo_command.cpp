#include "app/demo_command.h"

#include "analysis/evaluate.h"
#include "app/process_command.h"
#include "app/progress.h"
#include "geometry/files.h"
#include "pipeline/process_shot.h"
#include "stick_template/stick_template.h"
#include "synth/synthesize.h"

#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace sb::app {

namespace fs = std::filesystem;

void add_demo_command(CLI::App& app, const std::string& device) {
  struct Args {
    int frames = 60;
    bool full = false;
    std::string out = "out/demo", preset = "slapshot", backend = "cpu";
    std::uint64_t seed = 2026;  // no test uses it
    std::optional<int> peak_frame;
  };
  auto args = std::make_shared<Args>();
  CLI::App* cmd = app.add_subcommand("demo", "Synthesize a shot, reconstruct it and compare with the truth");
  cmd->add_option("--frames", args->frames, "frames of the synthetic shot")->check(CLI::Range(2, 100000))->capture_default_str();
  cmd->add_flag("--full", args->full, "the whole second of the shot: 275 frames");
  cmd->add_option("--preset", args->preset, "slapshot or wristshot")
      ->check(CLI::IsMember({"slapshot", "wristshot"}))
      ->capture_default_str();
  cmd->add_option("--peak-frame", args->peak_frame,
                  "frame where the bend peaks (default: 45% into the shot); past the last frame: the rise alone, "
                  "the first frames of a longer shot (a quick check)")
      ->check(CLI::Range(0, 200000));
  cmd->add_option("--seed", args->seed, "seed of the synthetic sensor noise")->capture_default_str();
  cmd->add_option("--backend", args->backend,
                  "cpu, gpu, or both: the gpu backend's result goes to OUT/result_gpu and the two are compared")
      ->check(CLI::IsMember({"cpu", "gpu", "both"}))
      ->capture_default_str();
  cmd->add_option("--out", args->out, "where the shot (OUT/shot) and the result (OUT/result) go; replaced")
      ->capture_default_str();
  cmd->callback([args, &device] {
    const fs::path shot = fs::path(args->out) / "shot";
    // One result per backend: OUT/result for the first, OUT/result_gpu for the gpu one of both.
    std::vector<std::pair<Backend, fs::path>> runs;
    if (args->backend == "both")
      runs = {{Backend::cpu, fs::path(args->out) / "result"}, {Backend::gpu, fs::path(args->out) / "result_gpu"}};
    else
      runs = {{backend_from_string(args->backend), fs::path(args->out) / "result"}};
    const fs::path agreement_json = fs::path(args->out) / "backends.json";
    const int steps = static_cast<int>(runs.size()) + 2;
    synth::SynthOptions synth_options;
    synth_options.preset = args->preset;
    synth_options.frames = args->full ? 275 : args->frames;
    synth_options.seed = args->seed;
    synth_options.peak_frame = args->peak_frame;
    if (const std::string problem = synth::bent_start_problem(synth_options); !problem.empty())
      throw std::invalid_argument(problem);
    fs::remove_all(shot);
    for (const auto& run : runs) fs::remove_all(run.second);
    fs::remove(agreement_json);
    std::printf("1/%d synthesizing a %d-frame %s into %s\n", steps, synth_options.frames, args->preset.c_str(), shot.c_str());
    {
      ProgressLine progress("synth");
      synth_options.progress = [&progress](int done, int total) { progress.update(done, total); };
      const synth::SynthReport r = synth::synthesize_shot(synth_options, shot);
      progress.finish();
      std::printf("    %d frame pairs in %.1f s (%.2f s per pair)\n", r.frames, r.total_seconds,
                  r.render_seconds / r.frames);
    }

    const StickTemplate stick = load_template(shot / "truth" / "template");
    std::vector<ProcessSummary> summaries;
    for (std::size_t k = 0; k < runs.size(); ++k) {
      const auto& [backend, result] = runs[k];
      std::printf("%zu/%d processing on the %s backend into %s\n", k + 2, steps, to_string(backend), result.c_str());
      ProcessOptions options;
      options.backend = backend;
      options.device = device;
      ProgressLine progress("process");
      options.progress = [&progress](int done, int total) { progress.update(done, total); };
      summaries.push_back(process_shot(shot, stick, result, options));
      progress.finish();
      print_process_summary(summaries.back(), result.string());
    }

    std::printf("%d/%d evaluating against the truth\n", steps, steps);
    std::vector<ShotEvaluation> evaluations;
    for (std::size_t k = 0; k < runs.size(); ++k) {
      const fs::path& result = runs[k].second;
      const ShotEvaluation& e = evaluations.emplace_back(evaluate_reconstruction(result, shot));
      write_file_atomically(result / "eval.json", [&](std::ostream& out) { out << to_json(e).dump(2) << '\n'; }, false);
      const ProcessSummary& summary = summaries[k];
      const double ms_per_frame = summary.median_ms.count("total") ? summary.median_ms.at("total") : std::nan("");
      std::printf("\n== stickbend demo: %s, %zu frames, %s backend ==\n", args->preset.c_str(), e.frames.size(),
                  summary.backend.c_str());
      std::printf("maximum bend A-B: measured %.2f deg, true %.2f deg (error %+.2f)\n", e.max_angle_ab_deg,
                  e.truth_max_angle_ab_deg, e.max_angle_ab_error_deg);
      std::printf("maximum bend A-C: measured %.2f deg, true %.2f deg (error %+.2f)\n", e.max_angle_ac_deg,
                  e.truth_max_angle_ac_deg, e.max_angle_ac_error_deg);
      std::printf("shaft RMS vertex error %.2f mm (mean over frames), blade %.2f mm; %d failed frames\n",
                  e.mean_shaft_rms_mm, e.mean_blade_rms_mm, e.failed_frames);
      if (std::isfinite(ms_per_frame))
        std::printf("%.0f ms per frame (median, %s); the reference system: about 100,000 ms\n", ms_per_frame,
                    summary.device.c_str());
      else
        std::printf("no frame reconstructed (%s): no time per frame\n", summary.device.c_str());
      std::printf("outputs: %s (meshes/, angles.csv, markers.csv, strain/, report.json, bend.png, eval.json)\n",
                  result.c_str());
    }
    if (evaluations.size() == 2) {
      const BackendAgreement a = compare_backends(evaluations[0], evaluations[1]);
      write_file_atomically(agreement_json, [&](std::ostream& out) { out << to_json(a).dump(2) << '\n'; }, false);
      std::printf("\n== gpu backend against cpu ==\n");
      std::printf("maximum bend: A-B %.2f deg apart, A-C %.2f deg apart\n", a.max_angle_ab_deg, a.max_angle_ac_deg);
      std::printf("per frame: %zu of %zu angles within %.1f deg, median %.3f deg, worst %.2f deg (frame %d)",
                  a.within, a.angles, a.tolerance_deg, a.median_deg, a.worst_deg, a.worst_frame);
      if (a.unmatched_frames > 0) std::printf("; %d frames failed on one backend only", a.unmatched_frames);
      std::printf("\nwrote %s\n", agreement_json.c_str());
    }
  });
}

}  // namespace sb::app
