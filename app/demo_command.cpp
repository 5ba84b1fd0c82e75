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

namespace sb::app {

namespace fs = std::filesystem;

void add_demo_command(CLI::App& app, const std::string& device) {
  struct Args {
    int frames = 60;
    bool full = false;
    std::string out = "out/demo", preset = "slapshot", backend = "cpu";
    std::uint64_t seed = 2026;  // no test uses it
  };
  auto args = std::make_shared<Args>();
  CLI::App* cmd = app.add_subcommand("demo", "Synthesize a shot, reconstruct it and compare with the truth");
  cmd->add_option("--frames", args->frames, "frames of the synthetic shot")->check(CLI::Range(2, 100000))->capture_default_str();
  cmd->add_flag("--full", args->full, "the whole second of the shot: 275 frames");
  cmd->add_option("--preset", args->preset, "slapshot or wristshot")
      ->check(CLI::IsMember({"slapshot", "wristshot"}))
      ->capture_default_str();
  cmd->add_option("--seed", args->seed, "seed of the synthetic sensor noise")->capture_default_str();
  cmd->add_option("--backend", args->backend, "cpu or gpu")->check(CLI::IsMember({"cpu", "gpu"}))->capture_default_str();
  cmd->add_option("--out", args->out, "where the shot (OUT/shot) and the result (OUT/result) go; replaced")
      ->capture_default_str();
  cmd->callback([args, &device] {
    const fs::path shot = fs::path(args->out) / "shot", result = fs::path(args->out) / "result";
    fs::remove_all(shot);
    fs::remove_all(result);
    synth::SynthOptions synth_options;
    synth_options.preset = args->preset;
    synth_options.frames = args->full ? 275 : args->frames;
    synth_options.seed = args->seed;
    std::printf("1/3 synthesizing a %d-frame %s into %s\n", synth_options.frames, args->preset.c_str(), shot.c_str());
    {
      ProgressLine progress("synth");
      synth_options.progress = [&progress](int done, int total) { progress.update(done, total); };
      const synth::SynthReport r = synth::synthesize_shot(synth_options, shot);
      progress.finish();
      std::printf("    %d frame pairs in %.1f s (%.2f s per pair)\n", r.frames, r.total_seconds,
                  r.render_seconds / r.frames);
    }

    std::printf("2/3 processing on the %s backend into %s\n", args->backend.c_str(), result.c_str());
    ProcessOptions options;
    options.backend = backend_from_string(args->backend);
    options.device = device;
    ProcessSummary summary;
    {
      ProgressLine progress("process");
      options.progress = [&progress](int done, int total) { progress.update(done, total); };
      summary = process_shot(shot, load_template(shot / "truth" / "template"), result, options);
      progress.finish();
    }
    print_process_summary(summary, result.string());

    std::printf("3/3 evaluating against the truth\n");
    const ShotEvaluation e = evaluate_reconstruction(result, shot);
    const fs::path eval_json = result / "eval.json";
    write_file_atomically(eval_json, [&](std::ostream& out) { out << to_json(e).dump(2) << '\n'; }, false);
    const double ms_per_frame = summary.median_ms.count("total") ? summary.median_ms.at("total") : std::nan("");
    std::printf("\n== stickbend demo: %s, %zu frames, %s backend ==\n", args->preset.c_str(), e.frames.size(),
                summary.backend.c_str());
    std::printf("maximum bend A-B: measured %.2f deg, true %.2f deg (error %+.2f)\n", e.max_angle_ab_deg,
                e.truth_max_angle_ab_deg, e.max_angle_ab_error_deg);
    std::printf("maximum bend A-C: measured %.2f deg, true %.2f deg (error %+.2f)\n", e.max_angle_ac_deg,
                e.truth_max_angle_ac_deg, e.max_angle_ac_error_deg);
    std::printf("shaft RMS vertex error %.2f mm (mean over frames), blade %.2f mm; %d failed frames\n",
                e.mean_shaft_rms_mm, e.mean_blade_rms_mm, e.failed_frames);
    std::printf("%.0f ms per frame (median, %s); the reference system: about 100,000 ms\n", ms_per_frame,
                summary.device.c_str());
    std::printf("outputs: %s (meshes/, angles.csv, markers.csv, strain/, report.json, bend.png, eval.json)\n",
                result.c_str());
  });
}

}  // namespace sb::app
