#include "capture/aravis_source.h"

#include <arv.h>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <atomic>
#include <cstring>
#include <thread>

namespace sb {

namespace {

// Throws when an Aravis call left an error: "camera 'ID': cannot set the exposure: <why>".
void check(GError*& error, const std::string& camera, const std::string& what) {
  if (!error) return;
  const std::string message = error->message;
  g_clear_error(&error);
  throw CameraError("camera '" + camera + "': cannot " + what + ": " + message);
}

const char* status_text(ArvBufferStatus s) {
  switch (s) {
    case ARV_BUFFER_STATUS_SUCCESS:
      return "complete";
    case ARV_BUFFER_STATUS_CLEARED:
      return "cleared buffer";
    case ARV_BUFFER_STATUS_TIMEOUT:
      return "buffer timed out before all packets arrived";
    case ARV_BUFFER_STATUS_MISSING_PACKETS:
      return "missing packets";
    case ARV_BUFFER_STATUS_WRONG_PACKET_ID:
      return "wrong packet id";
    case ARV_BUFFER_STATUS_SIZE_MISMATCH:
      return "image larger than the buffer";
    case ARV_BUFFER_STATUS_FILLING:
      return "buffer still filling";
    case ARV_BUFFER_STATUS_ABORTED:
      return "acquisition aborted";
    default:
      return "damaged buffer";
  }
}

// A camera pixel format the shot can take, and how it becomes the shot's.
struct CameraFormat {
  std::string name;  // GenICam's
  PixelFormat shot;
  int conversion;  // cv::cvtColor code, -1: none
};

const CameraFormat kFormats[] = {
    {"Mono8", PixelFormat::mono8, -1},
    {"RGB8", PixelFormat::rgb8, cv::COLOR_RGB2BGR},
    {"RGB8Packed", PixelFormat::rgb8, cv::COLOR_RGB2BGR},
    // Colour industrial cameras mostly stream Bayer: demosaiced here.
    {"BayerRG8", PixelFormat::rgb8, cv::COLOR_BayerRGGB2BGR},
    {"BayerBG8", PixelFormat::rgb8, cv::COLOR_BayerBGGR2BGR},
    {"BayerGR8", PixelFormat::rgb8, cv::COLOR_BayerGRBG2BGR},
    {"BayerGB8", PixelFormat::rgb8, cv::COLOR_BayerGBRG2BGR},
};

std::string available_ids(bool fake) {
  std::string ids;
  for (const CameraInfo& c : list_cameras(fake)) ids += (ids.empty() ? "" : ", ") + c.id;
  return ids.empty() ? "none" : ids;
}

// One configured camera and its stream.
struct Camera {
  std::string id;
  ArvCamera* camera = nullptr;
  ArvStream* stream = nullptr;
  ArvBuffer* held = nullptr;    // the buffer whose data the last CameraFrame points into
  std::size_t frame_bytes = 0;  // of the camera's format
  int conversion = -1;          // cv::cvtColor code to the shot's format, -1: none
  cv::Mat converted;
  // GigE Vision 1.x block ids are 16 bits and skip 0 when they wrap: unwrapped here.
  std::uint64_t last_raw_id = 0;
  std::uint64_t wraps = 0;
  bool first = true;

  ~Camera() {
    if (stream) g_object_unref(stream);
    if (camera) g_object_unref(camera);
  }

  // A damaged buffer's id may be garbage: it is unwrapped but never taken as the last id.
  std::uint64_t unwrap(std::uint64_t raw, bool trusted) {
    std::uint64_t w = wraps;
    if (!first && raw < last_raw_id && last_raw_id <= 0xFFFF && last_raw_id - raw > 0x8000) w += 0xFFFF;
    if (trusted) {
      first = false;
      last_raw_id = raw;
      wraps = w;
    }
    return raw + w;
  }
};

class AravisSource : public FrameSource {
 public:
  explicit AravisSource(const CameraSettings& s) : settings_(s) {
    if (s.fake_interface) arv_enable_interface("Fake");
    arv_update_device_list();
    for (int c = 0; c < 2; ++c) open(c);
  }

  ~AravisSource() override { stop(); }

  int width() const override { return settings_.width; }
  int height() const override { return settings_.height; }
  PixelFormat pixel_format() const override { return settings_.pixel_format; }
  double fps() const override { return settings_.fps; }
  bool synchronized() const override { return settings_.trigger != Trigger::free; }
  std::string camera_name(int camera) const override { return cameras_[camera].id; }

  void start() override {
    GError* error = nullptr;
    for (Camera& c : cameras_) {
      arv_camera_start_acquisition(c.camera, &error);
      check(error, c.id, "start the acquisition");
    }
    running_ = true;
    if (settings_.trigger == Trigger::software) {
      // Some cameras (Aravis's fake ones among them) send a frame as acquisition starts, before
      // any trigger: one camera's extra frame would shift every pair, so it is discarded.
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
      for (Camera& c : cameras_) {
        while (ArvBuffer* b = arv_stream_try_pop_buffer(c.stream)) arv_stream_push_buffer(c.stream, b);
      }
      trigger_thread_ = std::thread([this] { fire_software_triggers(); });
    }
  }

  void stop() override {
    if (!running_) return;
    running_ = false;
    if (trigger_thread_.joinable()) trigger_thread_.join();
    for (Camera& c : cameras_) {
      // Stopping is best effort: a camera that vanished cannot be told to stop.
      arv_camera_stop_acquisition(c.camera, nullptr);
      if (c.held) {
        arv_stream_push_buffer(c.stream, c.held);
        c.held = nullptr;
      }
    }
  }

  std::optional<CameraFrame> next(int camera, std::chrono::milliseconds timeout) override {
    Camera& c = cameras_[camera];
    if (c.held) {
      arv_stream_push_buffer(c.stream, c.held);
      c.held = nullptr;
    }
    ArvBuffer* buffer = arv_stream_timeout_pop_buffer(c.stream, static_cast<guint64>(timeout.count()) * 1000);
    if (!buffer) return std::nullopt;
    c.held = buffer;
    CameraFrame f;
    const ArvBufferStatus status = arv_buffer_get_status(buffer);
    f.complete = status == ARV_BUFFER_STATUS_SUCCESS;
    f.sequence = c.unwrap(arv_buffer_get_frame_id(buffer), f.complete);
    const guint64 ts = arv_buffer_get_timestamp(buffer);
    f.host_timestamp_ns = static_cast<std::int64_t>(arv_buffer_get_system_timestamp(buffer));
    f.timestamp_ns = ts != 0 ? static_cast<std::int64_t>(ts) : f.host_timestamp_ns;
    if (!f.complete) {
      f.problem = status_text(status);
      return f;
    }
    std::size_t size = 0;
    const void* data = arv_buffer_get_data(buffer, &size);
    if (size < c.frame_bytes) {
      f.complete = false;
      f.problem = "buffer of " + std::to_string(size) + " bytes, expected " + std::to_string(c.frame_bytes);
      return f;
    }
    if (c.conversion >= 0) {
      const int type = c.conversion == cv::COLOR_RGB2BGR ? CV_8UC3 : CV_8UC1;
      const cv::Mat raw(settings_.height, settings_.width, type, const_cast<void*>(data));
      cv::cvtColor(raw, c.converted, c.conversion);
      f.data = c.converted.data;
    } else {
      f.data = static_cast<const std::uint8_t*>(data);
    }
    return f;
  }

 private:
  void open(int index) {
    Camera& c = cameras_[index];
    c.id = settings_.ids[index];
    GError* error = nullptr;
    c.camera = arv_camera_new(c.id.c_str(), &error);
    if (!c.camera) {
      g_clear_error(&error);
      throw CameraError("camera '" + c.id + "' not found; the cameras Aravis sees: " +
                        available_ids(settings_.fake_interface) + " (stickbend cameras lists them)");
    }
    const CameraSettings& s = settings_;
    int sensor_w = 0, sensor_h = 0;
    arv_camera_get_sensor_size(c.camera, &sensor_w, &sensor_h, &error);
    check(error, c.id, "read the sensor size");
    if (s.width > sensor_w || s.height > sensor_h) {
      throw CameraError("camera '" + c.id + "': region " + std::to_string(s.width) + "x" + std::to_string(s.height) +
                        " is larger than its sensor (" + std::to_string(sensor_w) + "x" + std::to_string(sensor_h) +
                        ")");
    }
    const int x = s.offset_x >= 0 ? s.offset_x : (sensor_w - s.width) / 4 * 2;  // centred, even
    const int y = s.offset_y >= 0 ? s.offset_y : (sensor_h - s.height) / 4 * 2;
    arv_camera_set_region(c.camera, x, y, s.width, s.height, &error);
    check(error, c.id,
          "set the region " + std::to_string(s.width) + "x" + std::to_string(s.height) + "+" + std::to_string(x) + "+" +
              std::to_string(y));
    int got_x = 0, got_y = 0, got_w = 0, got_h = 0;
    arv_camera_get_region(c.camera, &got_x, &got_y, &got_w, &got_h, &error);
    check(error, c.id, "read the region back");
    if (got_w != s.width || got_h != s.height) {
      throw CameraError("camera '" + c.id + "' took the region as " + std::to_string(got_w) + "x" +
                        std::to_string(got_h) + " instead of " + std::to_string(s.width) + "x" +
                        std::to_string(s.height) + ": choose a size its increments allow");
    }
    const CameraFormat format = choose_format(c, s);
    arv_camera_set_pixel_format_from_string(c.camera, format.name.c_str(), &error);
    check(error, c.id, "set the pixel format " + format.name);
    c.conversion = format.conversion;
    c.frame_bytes = static_cast<std::size_t>(s.width) * static_cast<std::size_t>(s.height) *
                    (format.conversion == cv::COLOR_RGB2BGR ? 3u : 1u);
    if (s.exposure_us > 0) {
      arv_camera_set_exposure_time(c.camera, s.exposure_us, &error);
      check(error, c.id, "set the exposure to " + std::to_string(s.exposure_us) + " us");
    }
    if (s.gain >= 0) {
      arv_camera_set_gain(c.camera, s.gain, &error);
      check(error, c.id, "set the gain to " + std::to_string(s.gain));
    }
    // The frame rate first: Aravis turns the frame trigger off when it sets a rate. Triggered,
    // the pulses set the rate: the camera's own limit goes to its maximum so it skips none.
    if (arv_camera_is_frame_rate_available(c.camera, nullptr)) {
      double rate = s.fps, lowest = 0, highest = 0;
      if (s.trigger != Trigger::free) {
        arv_camera_get_frame_rate_bounds(c.camera, &lowest, &highest, &error);
        check(error, c.id, "read the frame rate range");
        rate = highest;
      }
      arv_camera_set_frame_rate(c.camera, rate, &error);
      check(error, c.id, "set the frame rate to " + std::to_string(rate));
    }
    switch (s.trigger) {
      case Trigger::free:
        arv_camera_clear_triggers(c.camera, &error);
        break;
      case Trigger::line0:
        arv_camera_set_trigger(c.camera, "Line0", &error);
        break;
      case Trigger::line1:
        arv_camera_set_trigger(c.camera, "Line1", &error);
        break;
      case Trigger::software:
        arv_camera_set_trigger(c.camera, "Software", &error);
        break;
    }
    check(error, c.id, "set the trigger");
    c.stream = arv_camera_create_stream(c.camera, nullptr, nullptr, &error);
    if (!c.stream) {
      if (!error) throw CameraError("camera '" + c.id + "': cannot create a stream");
      check(error, c.id, "create a stream");
    }
    const guint payload = arv_camera_get_payload(c.camera, &error);
    check(error, c.id, "read the payload size");
    for (int i = 0; i < s.stream_buffers; ++i) arv_stream_push_buffer(c.stream, arv_buffer_new(payload, nullptr));
  }

  // The requested camera format, else the first one the camera offers for the shot's format.
  static CameraFormat choose_format(const Camera& c, const CameraSettings& s) {
    std::vector<std::string> offered;
    guint n = 0;
    if (const char** names = arv_camera_dup_available_pixel_formats_as_strings(c.camera, &n, nullptr)) {
      for (guint i = 0; i < n; ++i) offered.emplace_back(names[i] ? names[i] : "");
      g_free(names);
    }
    std::string usable;
    for (const CameraFormat& f : kFormats) {
      if (f.shot != s.pixel_format) continue;
      usable += (usable.empty() ? "" : ", ") + f.name;
      const bool is_offered = std::find(offered.begin(), offered.end(), f.name) != offered.end();
      if (s.camera_format.empty() ? is_offered : f.name == s.camera_format) return f;
    }
    std::string all;
    for (const std::string& o : offered) all += (all.empty() ? "" : ", ") + o;
    throw CameraError(
        "camera '" + c.id +
        "': " + (s.camera_format.empty() ? "offers no format for " : "format " + s.camera_format + " cannot give ") +
        (s.pixel_format == PixelFormat::mono8 ? "mono8" : "rgb8") + " shots (usable: " + usable +
        "; the camera offers: " + (all.empty() ? "none listed" : all) + ")");
  }

  void fire_software_triggers() {
    const auto period = std::chrono::duration_cast<std::chrono::steady_clock::duration>(
        std::chrono::duration<double>(1.0 / settings_.fps));
    auto due = std::chrono::steady_clock::now();
    while (running_) {
      // A failed trigger shows up as a missing frame, which the capture counts.
      for (Camera& c : cameras_) arv_camera_software_trigger(c.camera, nullptr);
      due += period;
      std::this_thread::sleep_until(due);
    }
  }

  CameraSettings settings_;
  Camera cameras_[2];
  std::atomic<bool> running_{false};
  std::thread trigger_thread_;
};

}  // namespace

std::vector<CameraInfo> list_cameras(bool fake_interface) {
  if (fake_interface) arv_enable_interface("Fake");
  arv_update_device_list();
  std::vector<CameraInfo> cameras;
  const auto text = [](const char* s) { return std::string(s ? s : ""); };
  for (unsigned i = 0; i < arv_get_n_devices(); ++i) {
    cameras.push_back({text(arv_get_device_id(i)), text(arv_get_device_vendor(i)), text(arv_get_device_model(i)),
                       text(arv_get_device_serial_nbr(i)), text(arv_get_device_protocol(i)),
                       text(arv_get_device_address(i))});
  }
  return cameras;
}

std::unique_ptr<FrameSource> open_cameras(const CameraSettings& settings) {
  if (settings.ids[0].empty() || settings.ids[1].empty()) throw CameraError("two camera ids are needed");
  if (!(settings.fps > 0)) throw CameraError("the frame rate must be positive");
  return std::make_unique<AravisSource>(settings);
}

}  // namespace sb
