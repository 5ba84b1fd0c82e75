// Where capture gets its frames: two cameras streaming side by side. The Aravis cameras
// implement it (capture/aravis_source.h); tests use a scripted double, so the ring, pairing
// and writer logic (capture/acquisition.h) is exercised without a camera.
#pragma once

#include "capture/shot.h"

#include <chrono>
#include <cstdint>
#include <optional>
#include <string>

namespace sb {

// One buffer as a camera delivered it.
struct CameraFrame {
  // The camera's frame counter, unwrapped to 64 bits: a gap means frames the camera or the
  // link lost. Pairs free-running cameras; triggered ones are paired by timestamp.
  std::uint64_t sequence = 0;
  std::int64_t timestamp_ns = 0;       // the camera's clock
  std::int64_t host_timestamp_ns = 0;  // the host's clock at arrival; 0: unknown
  bool complete = true;                // false: the buffer arrived damaged (missing packets, ...)
  std::string problem;                 // why it is not complete
  // width * height * channels bytes (mono8: 1, rgb8: 3, BGR order), valid until the next
  // next() call for the same camera; null when !complete.
  const std::uint8_t* data = nullptr;
};

class FrameSource {
 public:
  virtual ~FrameSource() = default;
  virtual int width() const = 0;
  virtual int height() const = 0;
  virtual PixelFormat pixel_format() const = 0;
  virtual double fps() const = 0;
  // Whether the two cameras are triggered together at fps(), so that timestamps give the pair.
  virtual bool synchronized() const = 0;
  // camera 0 or 1, for messages.
  virtual std::string camera_name(int camera) const = 0;
  virtual void start() = 0;
  virtual void stop() = 0;
  // The next frame of `camera`, or nothing when none arrived within `timeout`. Called from one
  // thread per camera.
  virtual std::optional<CameraFrame> next(int camera, std::chrono::milliseconds timeout) = 0;
};

}  // namespace sb
