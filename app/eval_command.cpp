#include "app/eval_command.h"

#include "analysis/evaluate.h"
#include "geometry/files.h"

#include <nlohmann/json.hpp>

#include <cstdio>
#include <memory>

namespace sb::app {

void add_eval_command(CLI::App& app) {
  struct Args {
    std::string out, truth, json;
  };
  auto args = std::make_shared<Args>();
  CLI::App* cmd = app.add_subcommand("eval", "Compare a process output with the truth of a synthetic shot");
  cmd->add_option("OUT", args->out, "output of 'stickbend process' (holds meshes/)")->required()->check(CLI::ExistingDirectory);
  cmd->add_option("--truth", args->truth, "the synthetic shot (holds truth/)")->required()->check(CLI::ExistingDirectory);
  cmd->add_option("--json", args->json, "also write the evaluation as JSON here");
  cmd->callback([args] {
    if (!args->json.empty()) check_file_destination(args->json);
    const ShotEvaluation e = evaluate_reconstruction(args->out, args->truth);
    std::printf("frame  shaft rms/max mm  blade rms/max mm  A-B meas/true deg  A-C meas/true deg  quality\n");
    for (const FrameEvaluation& f : e.frames) {
      if (f.failed) {
        std::printf("%5d  failed: %s\n", f.frame, f.failure.c_str());
        continue;
      }
      std::printf("%5d  %6.2f / %6.2f   %6.2f / %6.2f   %6.2f / %6.2f    %6.2f / %6.2f   %s\n", f.frame, f.shaft_rms_mm,
                  f.shaft_max_mm, f.blade_rms_mm, f.blade_max_mm, f.angle_ab_deg, f.truth_angle_ab_deg, f.angle_ac_deg,
                  f.truth_angle_ac_deg, f.quality.c_str());
    }
    std::printf("\nframes: %zu (%d:%d of the shot), failed: %d, doubtful: %d\n", e.frames.size(), e.first_frame,
                e.end_frame, e.failed_frames, e.doubtful_frames);
    if (e.failed_frames == static_cast<int>(e.frames.size())) {
      if (!args->json.empty())
        write_file_atomically(args->json, [&](std::ostream& out) { out << to_json(e).dump(2) << '\n'; }, false);
      std::fprintf(stderr, "stickbend: error: no frame of %s was reconstructed: there is no error to measure\n",
                   args->out.c_str());
      throw CLI::RuntimeError(3);
    }
    std::printf("mean RMS vertex error: shaft %.2f mm, blade %.2f mm; largest vertex error %.2f mm\n",
                e.mean_shaft_rms_mm, e.mean_blade_rms_mm, e.max_vertex_error_mm);
    std::printf("maximum bend A-B: measured %.2f deg, true %.2f deg, error %+.2f deg\n", e.max_angle_ab_deg,
                e.truth_max_angle_ab_deg, e.max_angle_ab_error_deg);
    std::printf("maximum bend A-C: measured %.2f deg, true %.2f deg, error %+.2f deg\n", e.max_angle_ac_deg,
                e.truth_max_angle_ac_deg, e.max_angle_ac_error_deg);
    std::printf("largest angle error of a frame: %.2f deg rated ok, %.2f deg rated doubtful\n",
                e.worst_ok_angle_error_deg, e.worst_doubtful_angle_error_deg);
    if (e.straight_frames > 0)
      std::printf("a straight stick reads (%d frames with a true A-C under %.1f deg): A-B %.2f, A-C %.2f deg on average\n",
                  e.straight_frames, ShotEvaluation::kStraightDeg, e.straight_mean_angle_ab_deg, e.straight_mean_angle_ac_deg);
    if (e.bent_frames > 0)
      std::printf("where it bends most (%d frames with a true A-B of at least %.0f%% of its maximum): mean error A-B %+.2f, "
                  "A-C %+.2f deg (the systematic part)\n",
                  e.bent_frames, 100 * ShotEvaluation::kBentShare, e.bent_mean_angle_ab_error_deg, e.bent_mean_angle_ac_error_deg);
    if (!args->json.empty()) {
      write_file_atomically(args->json, [&](std::ostream& out) { out << to_json(e).dump(2) << '\n'; }, false);
      std::printf("wrote %s\n", args->json.c_str());
    }
    if (!e.complete) {
      std::fprintf(stderr,
                   "stickbend: error: %s is an interrupted run (report.json: not complete): these numbers cover "
                   "its frames %d:%d only; `process --resume` finishes it\n",
                   args->out.c_str(), e.first_frame, e.end_frame);
      throw CLI::RuntimeError(3);
    }
  });
}

}  // namespace sb::app
