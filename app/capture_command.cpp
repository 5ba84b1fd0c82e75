#include "app/capture_command.h"

#include "app/progress.h"
#include "app/shot_labels.h"
#include "app/signals.h"
#include "capture/aravis_source.h"
#include "capture/capture_shot.h"

#include <opencv2/imgcodecs.hpp>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <optional>
#include <sstream>
#include <thread>

#include <poll.h>
#include <signal.h>
#include <unistd.h>

namespace sb::app {

namespace {

std::atomic<bool> g_stop{false};
static_assert(std::atomic<bool>::is_always_lock_free, "set from a signal handler");

extern "C" void request_stop(int) { g_stop = true; }

// SIGINT (Ctrl-C) and SIGUSR1 end the capture and write it; a second Ctrl-C kills as usual.
void install_stop_signals() {
  on_signal(SIGINT, request_stop, true);
  on_signal(SIGUSR1, request_stop, true);
}

// "672x608" (centred) or "672x608+16+8".
void parse_roi(const std::string& text, CameraSettings& s) {
  std::istringstream in(text);
  char x = 0, plus1 = 0, plus2 = 0;
  bool ok = static_cast<bool>(in >> s.width >> x) && (x == 'x' || x == 'X') && static_cast<bool>(in >> s.height);
  if (ok && !in.eof() && in.peek() != EOF) {
    ok = static_cast<bool>(in >> plus1 >> s.offset_x >> plus2 >> s.offset_y) && plus1 == '+' && plus2 == '+';
  }
  if (!ok || s.width <= 0 || s.height <= 0 || (in >> x)) {
    throw CLI::ValidationError("--roi", "'" + text + "' is not WxH or WxH+X+Y, e.g. 672x608+0+0");
  }
}

Trigger parse_trigger(const std::string& t) {
  if (t == "line0") return Trigger::line0;
  if (t == "line1") return Trigger::line1;
  if (t == "software") return Trigger::software;
  return Trigger::free;
}

void print_report(const AcquisitionReport& r) {
  std::printf("pairs: %d written, %d complete, %d dropped (%d unpaired)\n", r.pairs, r.pairs_complete, r.pairs_dropped,
              r.unpaired);
  for (int c = 0; c < 2; ++c) {
    const CameraCounts& k = r.cameras[c];
    std::printf("camera %d: %d buffers, %d incomplete, %d with an unbelievable counter, %d lost, %d found the ring full\n",
                c, k.received, k.incomplete, k.unplaced, k.lost, k.overflow);
  }
  std::printf("%.2f s, %.1f pairs/s acquired, writer %.1f pairs/s, ring %d of %d pairs at most in use\n", r.seconds,
              r.acquired_pairs_per_s, r.written_pairs_per_s, r.ring_high_water, r.ring_pairs);
  const std::size_t shown = std::min<std::size_t>(r.dropped.size(), 10);
  for (std::size_t i = 0; i < shown; ++i)
    std::printf("  dropped %d: %s\n", r.dropped[i].index, r.dropped[i].reason.c_str());
  if (r.dropped.size() > shown) std::printf("  ... %zu more in capture.json\n", r.dropped.size() - shown);
  std::printf("stopped: %s\n", r.stopped_because.c_str());
}

struct CaptureCommandOptions {
  std::vector<std::string> cameras;
  CameraSettings camera;
  ShotCaptureOptions shot;
  std::string trigger = "line0", roi, pixel_format = "mono8", out, calibration;
  int camera_timeout_ms = 2000;
  bool png_while_capturing = false;
};

}  // namespace

void add_cameras_command(CLI::App& app) {
  auto fake = std::make_shared<bool>(false);
  CLI::App* cmd = app.add_subcommand("cameras", "List the GenICam cameras Aravis sees (USB3 Vision, GigE Vision)");
  cmd->add_flag("--fake-interface", *fake, "also list Aravis's in-process fake camera (Fake_1)");
  cmd->callback([fake] {
    const std::vector<CameraInfo> cameras = list_cameras(*fake);
    if (cameras.empty()) {
      std::printf("no camera found (check the cable, the power, and for USB3 Vision the udev rules)\n");
      return;
    }
    std::printf("%-32s %-14s %-20s %-14s %-12s %s\n", "id", "vendor", "model", "serial", "interface", "address");
    for (const CameraInfo& c : cameras) {
      std::printf("%-32s %-14s %-20s %-14s %-12s %s\n", c.id.c_str(), c.vendor.c_str(), c.model.c_str(),
                  c.serial.c_str(), c.interface.c_str(), c.address.c_str());
    }
  });
}

void add_capture_command(CLI::App& app) {
  auto o = std::make_shared<CaptureCommandOptions>();
  CLI::App* cmd =
      app.add_subcommand("capture", "Capture a shot from two cameras (camera 0 is the left, reference one)");
  cmd->add_option("--camera", o->cameras, "camera id (see stickbend cameras), given twice: camera 0, camera 1")
      ->required()
      ->expected(2);
  auto* frames =
      cmd->add_option("--frames", o->shot.acquisition.frames, "frame pairs to capture")->check(CLI::PositiveNumber);
  auto* seconds =
      cmd->add_option("--seconds", o->shot.acquisition.seconds, "seconds to capture")->check(CLI::PositiveNumber);
  frames->excludes(seconds);
  cmd->add_option("--pretrigger", o->shot.acquisition.pretrigger_s,
                  "keep the last S seconds and write them on Enter or SIGUSR1")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--out", o->out, "shot directory to write: new, empty, or a shot (replaced)")->required();
  cmd->add_flag("--force", o->shot.force, "write into an --out that holds other files, replacing only a shot's files");
  add_label_option(cmd, o->shot.labels);
  cmd->add_option("--calibration", o->calibration, "the rig's calibration.yml (else a placeholder is written)")
      ->check(CLI::ExistingFile);
  cmd->add_option("--trigger", o->trigger, "line0 or line1 (hardware sync), software, or free (unsynchronized)")
      ->check(CLI::IsMember({"line0", "line1", "software", "free"}))
      ->capture_default_str();
  cmd->add_option("--exposure-us", o->camera.exposure_us, "exposure time, microseconds (default: the camera's)")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--gain", o->camera.gain, "gain (default: the camera's)")->check(CLI::NonNegativeNumber);
  cmd->add_option("--fps", o->camera.fps, "frame rate; triggered, the trigger's rate")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd->add_option("--roi", o->roi, "region WxH (centred) or WxH+X+Y; default 672x608 centred");
  cmd->add_option("--pixel-format", o->pixel_format, "mono8 or rgb8")
      ->check(CLI::IsMember({"mono8", "rgb8"}))
      ->capture_default_str();
  cmd->add_option("--camera-format", o->camera.camera_format,
                  "the cameras' GenICam pixel format (Mono8, RGB8, BayerRG8, ...); default: chosen for --pixel-format");
  cmd->add_option("--ring", o->shot.acquisition.ring_pairs, "pairs held in memory while the writer catches up")
      ->check(CLI::Range(2, 100000))
      ->capture_default_str();
  cmd->add_option("--camera-timeout-ms", o->camera_timeout_ms, "a camera silent this long has stopped")
      ->check(CLI::Range(10, 600000))
      ->capture_default_str();
  cmd->add_flag("--fake-interface", o->camera.fake_interface, "allow Aravis's in-process fake camera (Fake_1)");
  cmd->add_flag("--png-while-capturing", o->png_while_capturing,
                "encode PNGs during the capture instead of spooling raw frames and converting after");
  cmd->callback([o] {
    CaptureCommandOptions& c = *o;
    AcquisitionOptions& a = c.shot.acquisition;
    if (a.frames == 0 && a.seconds == 0 && a.pretrigger_s == 0) {
      throw CLI::ValidationError("capture", "give --frames N, --seconds S or --pretrigger S");
    }
    c.camera.ids[0] = c.cameras[0];
    c.camera.ids[1] = c.cameras[1];
    if (!c.roi.empty()) parse_roi(c.roi, c.camera);
    c.camera.pixel_format = c.pixel_format == "rgb8" ? PixelFormat::rgb8 : PixelFormat::mono8;
    c.camera.trigger = parse_trigger(c.trigger);
    c.shot.spool = !c.png_while_capturing;
    // Enough Aravis buffers for a quarter second, so a busy moment does not starve the driver.
    c.camera.stream_buffers = std::max(16, static_cast<int>(c.camera.fps / 4));
    a.camera_timeout = std::chrono::milliseconds(c.camera_timeout_ms);
    if (!c.calibration.empty()) c.shot.calibration = c.calibration;
    c.shot.settings = {{"cameras", c.cameras},
                       {"trigger", c.trigger},
                       {"fps", c.camera.fps},
                       {"exposure_us", c.camera.exposure_us},
                       {"gain", c.camera.gain}};
    check_product_directory(c.out, shot_product(), c.shot.force);  // before the cameras start
    const std::unique_ptr<FrameSource> source = open_cameras(c.camera);
    if (c.camera.trigger == Trigger::free) {
      std::fprintf(stderr,
                   "stickbend: warning: --trigger free: the cameras are not synchronized, pairs are by order only\n");
    }
    std::printf("capturing: camera 0 %s, camera 1 %s, %dx%d %s at %.1f fps, trigger %s; Ctrl-C ends it and keeps it\n",
                c.cameras[0].c_str(), c.cameras[1].c_str(), c.camera.width, c.camera.height, c.pixel_format.c_str(),
                c.camera.fps, c.trigger.c_str());
    std::fflush(stdout);
    g_stop = false;
    install_stop_signals();
    a.stop = &g_stop;
    std::thread key_thread;
    std::atomic<bool> capturing{true};
    if (a.pretrigger_s > 0) {
      std::printf("pretrigger: keeping the last %.2f s; press Enter or send SIGUSR1 (kill -USR1 %d) to write them\n",
                  a.pretrigger_s, static_cast<int>(::getpid()));
      std::fflush(stdout);
      if (::isatty(0)) {
        key_thread = std::thread([&capturing] {
          pollfd p{0, POLLIN, 0};
          while (capturing && !g_stop) {
            if (::poll(&p, 1, 100) > 0) g_stop = true;
          }
        });
      }
    }
    ProgressLine progress("capture: converting to PNG");
    c.shot.convert_progress = [&progress, &capturing](int done, int total) {
      capturing = false;
      progress.update(done, total);
    };
    const ShotCaptureResult r = capture_shot(*source, c.shot, c.out);
    progress.finish();
    capturing = false;
    if (key_thread.joinable()) key_thread.join();
    signal(SIGINT, SIG_DFL);
    signal(SIGUSR1, SIG_DFL);
    print_report(r.acquisition);
    if (c.shot.spool) std::printf("converted to PNG in %.2f s\n", r.convert_seconds);
    for (const std::string& w : r.warnings) std::fprintf(stderr, "stickbend: warning: %s\n", w.c_str());
    if (r.shot_written) std::printf("wrote %s: %d frame pairs\n", c.out.c_str(), r.acquisition.pairs);
    if (!r.error.empty()) throw std::runtime_error(r.error);
  });
}

}  // namespace sb::app

namespace sb::app {

namespace {

struct BenchOptions {
  double seconds = 3;
  double fps = 275;
  int pairs = 200;
  std::string dir = "/tmp";  // the disk to measure: a scratch folder of the bench's own goes inside
};

// A frame like a sensor's: a smooth gradient under noise of sigma 3 grey levels, so PNG has
// as little to gain as on a real image (the fake camera's pattern compresses far better).
cv::Mat sensor_like_image(int width, int height, int seed) {
  cv::Mat image(height, width, CV_8UC1);
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x)
      image.at<std::uint8_t>(y, x) = static_cast<std::uint8_t>(40 + (x + y) * 150 / (width + height));
  }
  cv::Mat noise(height, width, CV_16SC1);
  cv::RNG rng(static_cast<std::uint64_t>(seed));
  rng.fill(noise, cv::RNG::NORMAL, 0, 3);
  cv::Mat sum;
  cv::add(image, noise, sum, cv::noArray(), CV_8UC1);
  return sum;
}

// Two cameras delivering sensor-like frames at a steady rate: the writer's side of a capture
// measured without the fake cameras' own limit (they render their pattern on this CPU).
class PacedSource : public FrameSource {
 public:
  PacedSource(double fps, int width, int height) : fps_(fps) {
    for (int c = 0; c < 2; ++c) images_[c] = sensor_like_image(width, height, c + 1);
  }
  int width() const override { return images_[0].cols; }
  int height() const override { return images_[0].rows; }
  PixelFormat pixel_format() const override { return PixelFormat::mono8; }
  double fps() const override { return fps_; }
  bool synchronized() const override { return true; }
  std::string camera_name(int camera) const override { return "paced" + std::to_string(camera); }
  void start() override { start_ = std::chrono::steady_clock::now(); }
  void stop() override {}
  std::optional<CameraFrame> next(int camera, std::chrono::milliseconds timeout) override {
    const auto due = start_ + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                  std::chrono::duration<double>(static_cast<double>(next_[camera]) / fps_));
    if (due > std::chrono::steady_clock::now() + timeout) {
      std::this_thread::sleep_for(timeout);
      return std::nullopt;
    }
    std::this_thread::sleep_until(due);
    CameraFrame f;
    f.sequence = next_[camera];
    f.timestamp_ns = static_cast<std::int64_t>(static_cast<double>(next_[camera]) * 1e9 / fps_);
    f.host_timestamp_ns = f.timestamp_ns;
    f.data = images_[camera].data;
    ++next_[camera];
    return f;
  }

 private:
  double fps_;
  cv::Mat images_[2];
  std::uint64_t next_[2] = {0, 0};
  std::chrono::steady_clock::time_point start_;
};

}  // namespace

void add_capture_bench_command(CLI::App& app) {
  auto o = std::make_shared<BenchOptions>();
  CLI::App* cmd = app.add_subcommand("capture-bench",
                                     "Sustained rate of two fake cameras, and of a 2-camera capture written to disk");
  cmd->add_option("--seconds", o->seconds, "length of each run")->check(CLI::PositiveNumber)->capture_default_str();
  cmd->add_option("--fps", o->fps, "frame rate asked")->check(CLI::PositiveNumber)->capture_default_str();
  cmd->add_option("--pairs", o->pairs, "pairs for the PNG encoder runs")
      ->check(CLI::Range(1, 100000))
      ->capture_default_str();
  cmd->add_option("--dir", o->dir,
                  "a directory on the disk to measure: the bench writes a scratch folder of its own inside it and "
                  "removes only that")
      ->check(CLI::ExistingDirectory)
      ->capture_default_str();
  cmd->callback([o] {
    namespace fs = std::filesystem;
    const int width = 672, height = 608;
    CameraSettings cam;
    cam.ids[0] = cam.ids[1] = "Fake_1";
    cam.fake_interface = true;
    cam.fps = o->fps;
    {
      const std::unique_ptr<FrameSource> source = open_cameras(cam);
      AcquisitionOptions a;
      a.seconds = o->seconds;
      const AcquisitionReport r = acquire_pairs(*source, a, [](const StereoPair&, std::int64_t, std::int64_t, bool) {});
      std::printf(
          "acquisition: 2 x Fake_1 %dx%d mono8, %.0f fps asked: %.1f pairs/s sustained over %.2f s, %d dropped%s\n",
          width, height, o->fps, r.acquired_pairs_per_s, r.seconds, r.pairs_dropped,
          r.error.empty() ? "" : (", error: " + r.error).c_str());
    }
    // Never --dir itself: it may hold anything, and the bench empties the folder it works in.
    const fs::path dir = fs::path(o->dir) / ("stickbend-capture-bench-" + std::to_string(::getpid()));
    fs::remove_all(dir);  // what an earlier bench of this pid left
    fs::create_directory(dir);
    for (const bool spool : {true, false}) {
      PacedSource source(o->fps, width, height);
      ShotCaptureOptions s;
      s.acquisition.seconds = o->seconds;
      s.spool = spool;
      const ShotCaptureResult r = capture_shot(source, s, dir / "shot");
      const AcquisitionReport& a = r.acquisition;
      std::printf(
          "capture to disk, %s: %d pairs at %.0f fps, %d lost to a full ring (%d of %d slots used), "
          "writer %.1f pairs/s%s%s\n",
          spool ? "raw spool + PNG after" : "PNG while capturing", a.pairs, o->fps, a.pairs_dropped, a.ring_high_water,
          a.ring_pairs, a.written_pairs_per_s,
          spool ? (", then PNG conversion " + std::to_string(std::lround(r.convert_seconds)) + " s").c_str() : "",
          r.error.empty() ? "" : (", error: " + r.error).c_str());
      fs::remove_all(dir / "shot");
    }
    const cv::Mat images[2] = {sensor_like_image(width, height, 1), sensor_like_image(width, height, 2)};
    for (const int level : {1, 0}) {
      const std::vector<int> params = {cv::IMWRITE_PNG_COMPRESSION, level};
      std::size_t bytes = 0;
      const auto t0 = std::chrono::steady_clock::now();
      for (int i = 0; i < o->pairs; ++i) {
        for (const cv::Mat& image : images) {
          std::vector<std::uint8_t> png;
          cv::imencode(".png", image, png, params);
          bytes += png.size();
        }
      }
      const double pps = o->pairs / std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      std::printf("PNG encoder, compression %d, one thread: %.1f pairs/s, %.2f MB per image\n", level, pps,
                  static_cast<double>(bytes) / (2.0 * o->pairs) / 1e6);
    }
    fs::remove_all(dir);
  });
}

}  // namespace sb::app
