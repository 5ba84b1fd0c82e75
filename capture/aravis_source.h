// GenICam cameras through Aravis (USB3 Vision, GigE Vision, and Aravis's own fake cameras):
// the list `stickbend cameras` prints and the FrameSource `stickbend capture` streams from.
#pragma once

#include "capture/frame_source.h"

#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

namespace sb {

// A camera that cannot be found, configured or streamed from.
class CameraError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct CameraInfo {
  std::string id;  // what --camera takes
  std::string vendor, model, serial;
  std::string interface;  // "USB3Vision", "GigEVision", "Fake"
  std::string address;
};

// Aravis's in-process "Fake" interface (camera "Fake_1") is off unless asked for: tests and
// the benchmark use it, a real rig does not want it listed.
std::vector<CameraInfo> list_cameras(bool fake_interface = false);

enum class Trigger { free, line0, line1, software };

struct CameraSettings {
  std::string ids[2];
  int width = 672, height = 608;
  int offset_x = -1, offset_y = -1;               // -1: centred on the sensor
  PixelFormat pixel_format = PixelFormat::mono8;  // the shot's
  // The camera's, by its GenICam name (Mono8, RGB8, BayerRG8, ...); empty: the first the
  // camera offers that gives `pixel_format` (Bayer is demosaiced).
  std::string camera_format;
  double exposure_us = 0;  // 0: leave the camera's
  double gain = -1;        // < 0: leave the camera's
  double fps = 275;
  Trigger trigger = Trigger::free;
  int stream_buffers = 64;  // Aravis buffers per camera, in flight between the driver and us
  bool fake_interface = false;
};

// Opens and configures both cameras; throws CameraError naming the camera and the setting.
// With Trigger::software a thread fires both cameras at `fps` while streaming.
std::unique_ptr<FrameSource> open_cameras(const CameraSettings& settings);

}  // namespace sb
