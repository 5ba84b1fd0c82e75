#include "app/synth_command.h"

#include "app/progress.h"
#include "app/shot_labels.h"
#include "synth/synthesize.h"

#include <algorithm>
#include <cstdio>
#include <memory>

namespace sb::app {

void add_synth_command(CLI::App& app) {
  auto options = std::make_shared<synth::SynthOptions>();
  auto out = std::make_shared<std::string>();
  auto rig_file = std::make_shared<std::string>();
  auto template_dir = std::make_shared<std::string>();
  CLI::App* cmd = app.add_subcommand("synth", "Render a synthetic stereo shot of a bending stick, with ground truth");
  cmd->add_option("--preset", options->preset, "slapshot or wristshot")
      ->check(CLI::IsMember({"slapshot", "wristshot"}))
      ->capture_default_str();
  auto bend_model = std::make_shared<std::string>();
  cmd->add_option("--bend-model", *bend_model,
                  "how the shaft bends: three-point (the presets': held at the top hand and the blade, pushed at the "
                  "bottom hand) or cantilever (clamped at the top hand, loaded at the blade)")
      ->check(CLI::IsMember({"three-point", "cantilever"}));
  cmd->add_option("--frames", options->frames, "frame pairs to render")->check(CLI::Range(1, 100000))->capture_default_str();
  cmd->add_option("--peak-frame", options->peak_frame,
                  "frame where the bend peaks (default: 45% into a slap shot); past the last frame: the rise alone, "
                  "the first frames of a longer shot")
      ->check(CLI::Range(-200000, 200000));
  cmd->add_option("--seed", options->seed, "seed of the sensor noise")->capture_default_str();
  cmd->add_option("--noise", options->noise_sigma, "sensor noise sigma, grey levels")->check(CLI::NonNegativeNumber)->capture_default_str();
  cmd->add_option("--samples", options->samples_per_pixel, "rays per pixel")->check(CLI::Range(1, 64))->capture_default_str();
  cmd->add_option("--exposure", options->exposure_s, "shutter time in seconds for motion blur (0: none)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  cmd->add_option("--rig", *rig_file, "rig JSON (distance_m, baseline_m, height_m, azimuth_deg, focal_px, width, height, fps)")
      ->check(CLI::ExistingFile);
  cmd->add_option("--template", *template_dir, "template bundle to bend (default: the procedural stick)")
      ->check(CLI::ExistingDirectory);
  cmd->add_option("--out", *out, "shot directory to write: new, empty, or a shot (replaced)")->required();
  add_label_option(cmd, options->labels);
  cmd->add_flag("--force", options->force, "write into an --out that holds other files, replacing only a shot's files");
  cmd->callback([options, out, rig_file, template_dir, bend_model] {
    if (!rig_file->empty()) options->rig = synth::read_rig_params(*rig_file);
    if (!bend_model->empty()) options->bend_model = synth::bend_model_from_string(*bend_model);
    if (!template_dir->empty()) options->template_dir = *template_dir;
    // Such a shot has its uses (a track that starts bent, issue 19), so it is made, with a word.
    if (const std::string problem = synth::bent_start_problem(*options); !problem.empty())
      std::fprintf(stderr, "synth: warning: %s; `process` fails its frames until the stick is straight\n", problem.c_str());
    ProgressLine progress("synth " + options->preset);
    options->progress = [&progress](int done, int total) { progress.update(done, total); };
    const synth::SynthReport r = synth::synthesize_shot(*options, *out);
    progress.finish();
    const auto [min0, max0] = std::minmax_element(r.stick_pixels[0].begin(), r.stick_pixels[0].end());
    const auto [min1, max1] = std::minmax_element(r.stick_pixels[1].begin(), r.stick_pixels[1].end());
    std::printf("wrote %s: %d frame pairs %dx%d, template of %d vertices\n", r.shot_dir.c_str(), r.frames,
                options->rig.width, options->rig.height, r.template_vertices);
    std::printf("stick pixels per frame: cam0 %d to %d, cam1 %d to %d\n", *min0, *max0, *min1, *max1);
    for (int f = 0; f < r.frames; ++f) {
      std::printf("  frame %3d: cam0 %5d px, cam1 %5d px\n", f, r.stick_pixels[0][static_cast<std::size_t>(f)],
                  r.stick_pixels[1][static_cast<std::size_t>(f)]);
    }
    std::printf("maximum bend: A-B %.2f deg, A-C %.2f deg (frame %d)\n", r.max_angle_ab_deg, r.max_angle_ac_deg,
                r.max_angle_ac_frame);
    std::printf("time: %.1f s in all, %.1f s rendering (%.2f s per frame pair)\n", r.total_seconds, r.render_seconds,
                r.render_seconds / r.frames);
  });
}

}  // namespace sb::app
