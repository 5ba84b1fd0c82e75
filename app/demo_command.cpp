#include "app/demo_command.h"

#include "app/progress.h"
#include "synth/synthesize.h"

#include <cstdio>
#include <filesystem>
#include <memory>

namespace sb::app {

void add_demo_command(CLI::App& app) {
  struct Args {
    int frames = 60;
    bool full = false;
    std::string out = "out/demo";
  };
  auto args = std::make_shared<Args>();
  CLI::App* cmd = app.add_subcommand("demo", "Synthesize a slap shot, reconstruct it and compare with the truth");
  cmd->add_option("--frames", args->frames, "frames of the synthetic shot")->check(CLI::Range(2, 100000))->capture_default_str();
  cmd->add_flag("--full", args->full, "the whole second of the shot: 275 frames");
  cmd->add_option("--out", args->out, "where the shot and the results go")->capture_default_str();
  cmd->callback([args] {
    synth::SynthOptions options;
    options.frames = args->full ? 275 : args->frames;
    const std::filesystem::path shot = std::filesystem::path(args->out) / "shot";
    std::printf("1/3 synthesizing a %d-frame slap shot into %s\n", options.frames, shot.c_str());
    ProgressLine progress("synth");
    options.progress = [&progress](int done, int total) { progress.update(done, total); };
    const synth::SynthReport r = synth::synthesize_shot(options, shot);
    progress.finish();
    std::printf("    %d frame pairs in %.1f s (%.2f s per pair); true maximum bend A-B %.2f deg, A-C %.2f deg\n",
                r.frames, r.total_seconds, r.render_seconds / r.frames, r.max_angle_ab_deg, r.max_angle_ac_deg);
    // Visibly unfinished: the per-frame pipeline (issues 5, 6, 7) is not built yet.
    std::printf("2/3 process: NOT IMPLEMENTED YET (reconstruction and bend step are still being built)\n");
    std::printf("3/3 eval: skipped (nothing to evaluate); run 'stickbend eval OUT --truth %s' once process exists\n",
                shot.c_str());
  });
}

}  // namespace sb::app
