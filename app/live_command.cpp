#include "app/live_command.h"

#include "app/live_session.h"
#include "app/signals.h"
#include "capture/acquisition.h"
#include "capture/aravis_source.h"
#include "capture/replay_source.h"
#include "stick_template/procedural.h"
#include "runtime/context.h"
#include "viewer/render_command.h"
#include "viewer/window.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <iostream>
#include <memory>
#include <thread>

#include <poll.h>
#include <unistd.h>

namespace sb::app {

namespace fs = std::filesystem;

namespace {

std::atomic<bool> g_quit{false};
std::atomic<int> g_trigger_signals{0};
static_assert(std::atomic<bool>::is_always_lock_free && std::atomic<int>::is_always_lock_free,
              "set from a signal handler");

extern "C" void on_quit_signal(int) { g_quit = true; }
extern "C" void on_trigger_signal(int) { g_trigger_signals.fetch_add(1); }

// SIGINT and SIGTERM end the session (the shot in hand is written, its processing stopped
// resumable); a second SIGINT kills as usual. SIGUSR1 triggers a shot.
// Installed first thing, so that a SIGUSR1 sent while the cameras start is counted, not fatal.
// A second SIGTERM is handled like the first (a supervisor may repeat it); a second SIGINT kills.
struct LiveSignals {
  static bool clear() {
    g_quit = false;
    g_trigger_signals = 0;
    return true;
  }
  const bool cleared = clear();  // before the handlers go in: no signal of this session is lost
  const ScopedSignalHandlers handlers{
      {SIGINT, on_quit_signal, true}, {SIGTERM, on_quit_signal, false}, {SIGUSR1, on_trigger_signal, false}};
};

struct LiveArgs {
  std::vector<std::string> cameras;
  std::string replay, calibration, template_dir, out, backend = "cpu", trigger = "line0", pixel_format = "mono8";
  std::string size = "1280x800", screenshot;
  bool procedural = false, headless = false, fake_interface = false, no_motion = false;
  double fps = 275, replay_lead_s = 0.5;
  int shots = -1;
  ShotTriggerOptions trigger_options;
};

StickTemplate load_stick(const LiveArgs& a, std::optional<fs::path>& template_dir, const ReplaySource* replay) {
  if (a.procedural) return build_template(make_procedural_stick(StickParams{})).stick;
  fs::path dir = a.template_dir;
  if (dir.empty() && replay) dir = named_template(replay->shot()).value_or(fs::path());
  if (dir.empty())
    throw CLI::ValidationError("live", "give a template: --template DIR or --procedural" +
                                           std::string(replay ? " (the replayed shot names none)" : ""));
  template_dir = dir;
  return load_template(dir);
}

}  // namespace

void add_live_command(CLI::App& app, const std::string& device) {
  auto a = std::make_shared<LiveArgs>();
  CLI::App* cmd = app.add_subcommand(
      "live", "The coach's loop: armed cameras, a shot on motion, key or signal, its bend on screen as it is processed");
  cmd->footer(
      "Each shot goes to SESSION/NNNN/shot (the shot format) and SESSION/NNNN/result (the output format), listed in\n"
      "SESSION/session.csv. Keys in the window: T or space triggers a shot, Q or Esc quits. SIGUSR1 triggers a shot\n"
      "once `armed` is printed (earlier it is ignored);\n"
      "SIGINT or SIGTERM ends the session: a shot in processing is written and left resumable\n"
      "(stickbend process SESSION/NNNN/shot --out SESSION/NNNN/result --resume).\n"
      "--headless prints one JSON object a line per event: armed, triggered, saved, frame, peak, done (and error).\n"
      "Exit status: 0; 1 on an error in the input, the options or the cameras; 3 when a shot failed (none of its\n"
      "frames reconstructed, or it could not be written).");
  auto* camera_ids = cmd->add_option("--camera", a->cameras, "camera id (see stickbend cameras), given twice: camera 0, camera 1")
                      ->expected(2);
  auto* replay = cmd->add_option("--replay", a->replay,
                                 "play a recorded SHOT as if from the cameras, at its frame rate")
                     ->check(CLI::ExistingDirectory);
  camera_ids->excludes(replay);
  cmd->add_option("--calibration", a->calibration, "the rig's calibration.yml (with --replay: default the shot's)")
      ->check(CLI::ExistingFile);
  auto* tmpl = cmd->add_option("--template", a->template_dir,
                               "template bundle ('stickbend template'; with --replay: default the one its shot names)")
                   ->check(CLI::ExistingDirectory);
  auto* proc = cmd->add_flag("--procedural", a->procedural, "use the built-in procedural stick as the template");
  tmpl->excludes(proc);
  cmd->add_option("--out", a->out, "session directory: new, empty, or an earlier session (shots are appended)")
      ->required();
  cmd->add_option("--backend", a->backend, "cpu (references) or gpu (Vulkan compute stages)")
      ->check(CLI::IsMember({"cpu", "gpu"}))
      ->capture_default_str();
  cmd->add_option("--pretrigger", a->trigger_options.pretrigger_s, "seconds kept from before the trigger")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  cmd->add_option("--posttrigger", a->trigger_options.posttrigger_s, "seconds kept from the trigger on")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd->add_flag("--no-motion-trigger", a->no_motion, "trigger only by key or SIGUSR1, not when the images change");
  cmd->add_option("--motion-fraction", a->trigger_options.motion_fraction,
                  "motion trigger: share of camera 0's pixels that must change")
      ->check(CLI::Range(1e-6, 1.0))
      ->capture_default_str();
  cmd->add_option("--shots", a->shots, "end the session after this many shots (default: 1 with --replay, else no limit)")
      ->check(CLI::Range(1, 1000000));
  cmd->add_option("--replay-lead", a->replay_lead_s, "with --replay: seconds of its first frame held still before it plays")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  cmd->add_flag("--headless", a->headless, "no window: JSON events on stdout, one a line");
  cmd->add_option("--size", a->size, "window size WIDTHxHEIGHT")->capture_default_str();
  cmd->add_option("--screenshot", a->screenshot, "save the window as a PNG once the first shot is done, then close");
  cmd->add_option("--trigger", a->trigger, "cameras: line0 or line1 (hardware sync), software, or free")
      ->check(CLI::IsMember({"line0", "line1", "software", "free"}))
      ->capture_default_str();
  cmd->add_option("--fps", a->fps, "cameras: frame rate; triggered, the trigger's rate")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd->add_option("--pixel-format", a->pixel_format, "cameras: mono8 or rgb8")
      ->check(CLI::IsMember({"mono8", "rgb8"}))
      ->capture_default_str();
  cmd->add_flag("--fake-interface", a->fake_interface, "allow Aravis's in-process fake camera (Fake_1)");
  cmd->callback([a, &device] {
    LiveArgs& args = *a;
    const LiveSignals signals;
    if (args.cameras.empty() && args.replay.empty())
      throw CLI::ValidationError("live", "give --camera ID0 --camera ID1, or --replay SHOT");
    if (!args.cameras.empty() && args.calibration.empty())
      throw CLI::ValidationError("live", "give --calibration CAL (the rig's calibration.yml) with --camera");
    if (!args.screenshot.empty() && args.headless)
      throw CLI::ValidationError("live", "--screenshot needs the window: leave out --headless");
    args.trigger_options.motion = !args.no_motion;

    // Everything that can be wrong is checked before the cameras are armed.
    std::unique_ptr<ReplaySource> replay_source;
    std::unique_ptr<FrameSource> cameras;
    if (!args.replay.empty()) replay_source = std::make_unique<ReplaySource>(args.replay, args.replay_lead_s);
    LiveSessionOptions s;
    s.out = args.out;
    s.stick = load_stick(args, s.template_dir, replay_source.get());
    const fs::path calibration =
        !args.calibration.empty() ? fs::path(args.calibration) : replay_source->shot().dir / replay_source->shot().info.calibration;
    s.calibration = read_stereo_calibration(calibration);
    if (replay_source) {
      const fs::path shot = fs::weakly_canonical(fs::absolute(args.replay));
      const fs::path session = fs::weakly_canonical(fs::absolute(args.out));
      if (std::mismatch(shot.begin(), shot.end(), session.begin(), session.end()).first == shot.end())
        throw FileError(args.out, "is the replayed shot or inside it: choose an --out outside " + shot.string());
    }
    if (!replay_source) {
      CameraSettings c;
      c.ids[0] = args.cameras[0];
      c.ids[1] = args.cameras[1];
      c.width = s.calibration.image_width;
      c.height = s.calibration.image_height;
      c.fps = args.fps;
      c.trigger = args.trigger == "line0"     ? Trigger::line0
                  : args.trigger == "line1"   ? Trigger::line1
                  : args.trigger == "software" ? Trigger::software
                                               : Trigger::free;
      c.pixel_format = args.pixel_format == "rgb8" ? PixelFormat::rgb8 : PixelFormat::mono8;
      c.stream_buffers = std::max(16, static_cast<int>(c.fps / 4));
      c.fake_interface = args.fake_interface;
      cameras = open_cameras(c);
      s.info.extra["capture"] = {{"cameras", args.cameras}, {"trigger", args.trigger}, {"fps", args.fps}};
    } else {
      s.info.labels = replay_source->shot().info.labels;
      s.info.extra["replay_of"] = fs::absolute(replay_source->shot().dir).string();
    }
    FrameSource& source = replay_source ? static_cast<FrameSource&>(*replay_source) : *cameras;
    if (s.calibration.image_width != source.width() || s.calibration.image_height != source.height())
      throw FileError(calibration, "is for " + std::to_string(s.calibration.image_width) + "x" +
                                       std::to_string(s.calibration.image_height) + " images but the cameras deliver " +
                                       std::to_string(source.width()) + "x" + std::to_string(source.height()) +
                                       ": give the rig's calibration (stickbend calibrate) or set the cameras' size");
    s.info.fps = source.fps();
    s.info.width = source.width();
    s.info.height = source.height();
    s.info.pixel_format = source.pixel_format();
    s.trigger = args.trigger_options;
    s.process.backend = backend_from_string(args.backend);
    s.process.device = device;
    s.shots = args.shots > 0 ? args.shots : replay_source ? 1 : 0;
    const bool headless = args.headless;
    s.event = [headless](const nlohmann::json& e) {
      if (headless) {
        std::cout << e.dump() << std::endl;
        return;
      }
      const std::string kind = e.at("event").get<std::string>();
      if (kind == "frame") return;  // the window shows them
      std::cout << "live: " << e.dump() << std::endl;
    };
    std::unique_ptr<gpu::Context> context;
    if (s.process.backend == Backend::gpu) {
      context = open_gpu_backend_device(device);
      s.process.context = context.get();
    }
    LiveSession session(std::move(s));

    std::atomic<bool> stop_cameras{false};
    AcquisitionOptions acquisition;
    acquisition.stop = &stop_cameras;
    if (replay_source) acquisition.frames = replay_source->total_frames();
    std::thread camera_thread([&] {
      AcquisitionReport report;
      try {
        report = acquire_pairs(source, acquisition, [&](const StereoPair& p, std::int64_t t0, std::int64_t t1, bool d) {
          session.add_pair(p, t0, t1, d);
        });
      } catch (const std::exception& e) {
        report.error = e.what();
      }
      session.stream_ended(report.error);
    });
    session.armed();
    int triggers_seen = 0;
    // Signals and, headless on a terminal, Enter: polled here, never acted on in the handler.
    const auto poll_inputs = [&] {
      for (const int n = g_trigger_signals.load(); triggers_seen < n; ++triggers_seen) session.trigger("signal");
      if (headless && ::isatty(0)) {
        pollfd p{0, POLLIN, 0};
        if (::poll(&p, 1, 0) > 0) {
          char line[256];
          if (::read(0, line, sizeof line) > 0) session.trigger("key");
        }
      }
      return !g_quit && !session.finished();
    };
    std::string window_error;
    if (headless) {
      while (poll_inputs()) std::this_thread::sleep_for(std::chrono::milliseconds(20));
    } else {
      viewer::LiveWindowOptions w;
      std::tie(w.width, w.height) = viewer::parse_size(args.size);
      w.device = device;
      if (!args.screenshot.empty()) {
        w.screenshot = args.screenshot;
        w.screenshot_when = [](const viewer::LiveSnapshot& v) {
          return !v.session.empty() && v.session.front().state.rfind("done", 0) == 0 && v.peak.has_value();
        };
      }
      bool quit_key = false;
      try {
        // The window stays after the last shot until it is closed, unless a screenshot ends it.
        viewer::run_live_window(
            w, [&] { return session.snapshot(); },
            [&](viewer::LiveCommand c) {
              if (c == viewer::LiveCommand::trigger) session.trigger("key");
              if (c == viewer::LiveCommand::quit) quit_key = true;
            },
            [&] {
              poll_inputs();
              return !quit_key && !g_quit;
            },
            std::cout);
      } catch (const viewer::NoWindowError& e) {
        window_error = std::string(e.what()) + " Or run live with --headless.";
      } catch (const std::exception& e) {
        window_error = e.what();
      }
      if (!session.finished()) g_quit = true;  // the window closed early: the session ends
    }
    stop_cameras = true;
    camera_thread.join();
    session.wait(g_quit);
    if (!window_error.empty()) throw std::runtime_error(window_error);
    if (g_quit) std::fprintf(stderr, "stickbend: live: stopped; every shot captured is in %s\n", args.out.c_str());
    if (!session.stream_error().empty())
      throw std::runtime_error("the cameras stopped: " + session.stream_error() + "; the shots captured before are in " +
                               args.out);
    if (session.shots_failed() > 0) {
      std::fprintf(stderr, "stickbend: live: %d of %d shots failed (session.csv says why)\n", session.shots_failed(),
                   session.shots_done());
      throw CLI::RuntimeError(3);
    }
    if (replay_source && session.shots_done() == 0 && !g_quit)
      throw std::runtime_error(
          "the replay of " + args.replay + " ended without a trigger: " +
          (args.no_motion ? std::string("--no-motion-trigger, and no key or SIGUSR1")
                          : "no pair changed more than --motion-fraction " +
                                std::to_string(args.trigger_options.motion_fraction) +
                                " of its pixels after a still --pretrigger time (a shot that moves from its first "
                                "frame needs --replay-lead)"));
  });
}

}  // namespace sb::app
