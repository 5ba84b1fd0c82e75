#include "app/process_command.h"

#include "app/progress.h"
#include "app/signals.h"
#include "capture/shot.h"
#include "pipeline/process_shot.h"
#include "stick_template/procedural.h"

#include <atomic>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <memory>
#include <optional>
#include <system_error>

namespace sb::app {

namespace {

// SIGINT or SIGTERM stops process after the frame in hand, with a word of what is left and how
// to go on (killed, it would leave a resumable result and say nothing); a second Ctrl-C kills.
std::atomic<bool> g_stop{false};
std::atomic<int> g_stop_signal{0};
static_assert(std::atomic<bool>::is_always_lock_free && std::atomic<int>::is_always_lock_free,
              "set from a signal handler");
extern "C" void on_stop_signal(int signal) {
  g_stop_signal = signal;
  g_stop = true;
}
struct StopSignals {
  static bool clear() {
    g_stop = false;
    g_stop_signal = 0;
    return true;
  }
  const bool cleared = clear();  // before the handlers go in
  const ScopedSignalHandlers handlers{{SIGINT, on_stop_signal, true}, {SIGTERM, on_stop_signal, false}};
};

// "A:B" (either side may be empty) into [first, end).
void parse_range(const std::string& text, int& first, int& end) {
  const auto colon = text.find(':');
  if (colon == std::string::npos) throw CLI::ValidationError("--frames", "expected A:B, e.g. 0:60 or 10:");
  // Digits only, all of each side: stoi would take "1e1" as 1 and "1abc" as 1.
  const auto whole = [&](const std::string& side, int empty_value) {
    if (side.empty()) return empty_value;
    int value = 0;
    const auto [rest, error] = std::from_chars(side.data(), side.data() + side.size(), value);
    if (side.size() > 9 || error != std::errc() || rest != side.data() + side.size() || side[0] == '-')
      throw CLI::ValidationError("--frames", "'" + text + "' is not A:B with frame numbers from 0 (at most 9 digits)");
    return value;
  };
  first = whole(text.substr(0, colon), 0);
  end = whole(text.substr(colon + 1), -1);
}

// A stiffness: finite and positive (CLI11's PositiveNumber lets NaN through).
const CLI::Validator kFinitePositive(
    [](const std::string& text) {
      double value = 0;
      const auto [rest, error] = std::from_chars(text.data(), text.data() + text.size(), value);
      if (error != std::errc() || rest != text.data() + text.size() || !std::isfinite(value) || !(value > 0))
        return std::string("must be a finite positive number, not '") + text + "'";
      return std::string();
    },
    "POSITIVE");

// A seed: a whole number, 0 or more (CLI11 would wrap -1 round to 2^64 - 1).
const CLI::Validator kSeed(
    [](const std::string& text) {
      std::uint64_t value = 0;
      const auto [rest, error] = std::from_chars(text.data(), text.data() + text.size(), value);
      if (error != std::errc() || rest != text.data() + text.size())
        return std::string("must be a whole number from 0 to 18446744073709551615, not '") + text + "'";
      return std::string();
    },
    "SEED");

// "0-6, 12, 20-21" from frame numbers in increasing order.
std::string frame_ranges(const std::vector<int>& frames) {
  std::string out;
  for (std::size_t i = 0; i < frames.size();) {
    std::size_t j = i;
    while (j + 1 < frames.size() && frames[j + 1] == frames[j] + 1) ++j;
    out += (out.empty() ? "" : ", ") + std::to_string(frames[i]) + (j > i ? "-" + std::to_string(frames[j]) : "");
    i = j + 1;
  }
  return out;
}

}  // namespace

void add_process_command(CLI::App& app, const std::string& device) {
  struct Args {
    std::string shot, template_dir, out, backend = "cpu", frames, markers, stereo = "auto", bend_solver = "auto";
    bool procedural = false, resume = false, no_final_alignment = false;
    fem::StickConstraintWeights weights = PipelineOptions{}.weights;
    std::uint64_t curve_seed = PipelineOptions{}.curve.seed;
  };
  auto args = std::make_shared<Args>();
  CLI::App* cmd = app.add_subcommand("process", "Reconstruct the bending stick in every frame of a shot");
  cmd->footer(
      "Exit status: 0 when the run completed with at least one frame reconstructed (frames that failed are listed\n"
      "in report.json and on the output); 1 on an error in the input or options (a message says which); 3 when\n"
      "every frame failed (report.json says why, frame by frame); 100 and up for a command line CLI11 rejects.");
  cmd->add_option("SHOT", args->shot, "shot directory (shot.json, calibration.yml, cam0/, cam1/)")
      ->required()
      ->check(CLI::ExistingDirectory);
  auto* tmpl = cmd->add_option("--template", args->template_dir,
                               "template bundle ('stickbend template'; default: the one shot.json names)")
                   ->check(CLI::ExistingDirectory);
  auto* proc = cmd->add_flag("--procedural", args->procedural, "use the built-in procedural stick as the template");
  tmpl->excludes(proc);
  cmd->add_option("--out", args->out, "result directory (see docs/output-format.md)")->required();
  cmd->add_option("--backend", args->backend, "cpu (references) or gpu (Vulkan compute stages)")
      ->check(CLI::IsMember({"cpu", "gpu"}))
      ->capture_default_str();
  cmd->add_option("--frames", args->frames, "frames A:B of the shot (B exclusive; default: all)");
  cmd->add_option("--markers", args->markers, "marker frames A, B, C as JSON (default: the template's)")
      ->check(CLI::ExistingFile);
  cmd->add_flag("--resume", args->resume,
                "continue an interrupted run in the same --out, over its frames unless --frames is given (where it "
                "holds none, start one: batch and Slurm tasks resume every unfinished shot so)");
  cmd->add_option("--stereo", args->stereo,
                  "stereo matcher: sgbm (OpenCV), sgm (ours; on the gpu backend the GPU stage, on the cpu backend "
                  "its plain C++ reference), or auto: sgm on the gpu backend unless the device is a CPU (lavapipe), "
                  "sgbm otherwise")
      ->check(CLI::IsMember({"auto", "sgbm", "sgm"}))
      ->capture_default_str();
  cmd->add_option("--bend-solver", args->bend_solver,
                  "gpu backend's bend step: gpu (the GPU solver), cpu (the CPU reference), or auto: gpu unless the "
                  "device is a CPU (lavapipe, where the GPU solver takes several times the CPU reference's time)")
      ->check(CLI::IsMember({"auto", "cpu", "gpu"}))
      ->capture_default_str();
  // Past 1e10 N/m a weight outweighs the stick's own stiffness (about 1e7 N/m a tet) so far that
  // the bend step's system is singular in double.
  cmd->add_option("--line-weight", args->weights.line,
                  "bend step: stiffness pulling each constraint-strip vertex onto the fitted curve (N/m)")
      ->check(kFinitePositive & CLI::Range(1e-3, 1e10))
      ->capture_default_str();
  cmd->add_option("--blade-weight", args->weights.blade, "bend step: stiffness holding the blade against roll (N/m)")
      ->check(kFinitePositive & CLI::Range(1e-3, 1e10))
      ->capture_default_str();
  cmd->add_flag("--no-final-alignment", args->no_final_alignment, "skip the last rigid fit of the bent shape");
  cmd->add_option("--curve-seed", args->curve_seed,
                  "seed of the shaft curve's RANSAC draws (report.json records it; another seed shows how much a "
                  "result owes to the draw)")
      ->check(kSeed)
      ->capture_default_str();
  cmd->callback([args, &device] {
    if (args->template_dir.empty() && !args->procedural) {
      const std::optional<std::filesystem::path> named = named_template(open_shot(args->shot));
      if (!named)
        throw CLI::ValidationError("process", "give a template: --template DIR or --procedural (shot.json names none)");
      args->template_dir = named->string();
    }
    ProcessOptions options;
    options.backend = backend_from_string(args->backend);
    options.device = device;
    if (!args->frames.empty()) parse_range(args->frames, options.first_frame, options.end_frame);
    if (!args->markers.empty()) options.markers = args->markers;
    options.resume = args->resume;
    options.pipeline.final_alignment = !args->no_final_alignment;
    options.pipeline.bend_solver = bend_solver_from_string(args->bend_solver);
    options.pipeline.stereo_method = stereo_method_from_string(args->stereo);
    options.pipeline.weights = args->weights;
    options.pipeline.curve.seed = args->curve_seed;
    const StickTemplate stick =
        args->procedural ? build_template(make_procedural_stick(StickParams{})).stick : load_template(args->template_dir);
    ProgressLine progress("process");
    options.progress = [&progress](int done, int total) { progress.update(done, total); };
    const StopSignals signals;
    options.cancel = &g_stop;
    ProcessSummary s;
    try {
      s = process_shot(args->shot, stick, args->out, options);
    } catch (const Cancelled& e) {
      progress.finish();
      std::fprintf(stderr, "stickbend: interrupted: %s; %s holds the frames done (report.json \"complete\": false)\n",
                   e.what(), args->out.c_str());
      throw CLI::RuntimeError(128 + g_stop_signal.load());
    }
    progress.finish();
    print_process_summary(s, args->out);
    if (s.frames > 0 && s.failed_frames == s.frames) {
      std::fprintf(stderr, "stickbend: error: every one of the %d frames failed: no frame reconstructed\n", s.frames);
      throw CLI::RuntimeError(3);
    }
  });
}

void print_process_summary(const ProcessSummary& s, const std::string& out) {
  std::printf("processed %d frames (%d resumed) on %s (%s, stereo %s, bend solver %s) in %.1f s; %d failed\n", s.frames,
              s.resumed_frames, s.backend.c_str(), s.device.c_str(), s.stereo.c_str(), s.bend_solver.c_str(), s.seconds, s.failed_frames);
  for (const std::string& f : s.failures) std::printf("  %s\n", f.c_str());
  if (!s.doubts.empty()) {
    // A doubtful frame keeps its shape and angles; it is listed so that none passes as plainly good.
    std::printf("%zu doubtful (in report.json and angles.csv):\n", s.doubts.size());
    constexpr std::size_t kShown = 8;
    std::size_t shown = 0;
    for (const auto& [frame, why] : s.doubts)
      if (shown++ < kShown) std::printf("  frame %d: %s\n", frame, why.c_str());
    if (s.doubts.size() > kShown) std::printf("  ... %zu more\n", s.doubts.size() - kShown);
  }
  const auto doubtful = [&](int frame) { return s.doubts.count(frame) ? ", doubtful" : ""; };
  std::printf("maximum bend A-B %.2f deg (frame %d%s), A-C %.2f deg (frame %d%s)\n", s.max_angle_ab_deg,
              s.max_angle_ab_frame, doubtful(s.max_angle_ab_frame), s.max_angle_ac_deg, s.max_angle_ac_frame,
              doubtful(s.max_angle_ac_frame));
  if (!s.peak_may_be_in_failed_frames.empty())
    std::printf("  of the frames reconstructed: the bend may have peaked in frames %s, which failed (at an end of\n"
                "  the shot or beside frames near the maximum; report.json: peak_may_be_in_failed_frames)\n",
                frame_ranges(s.peak_may_be_in_failed_frames).c_str());
  std::printf("median ms per frame:");
  for (const auto& [stage, ms] : s.median_ms) std::printf(" %s %.1f", stage.c_str(), ms);
  std::printf("\nwrote %s (meshes/, angles.csv, markers.csv, strain/, report.json, bend.png)\n", out.c_str());
}

}  // namespace sb::app
