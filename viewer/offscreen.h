// The mesh renderer drawing into an off-screen image: no window system needed (lavapipe in
// tests, a headless server for `stickbend render`). Vulkan-free header (pimpl).
#pragma once

#include <opencv2/core/mat.hpp>

#include <memory>
#include <string>

#include "viewer/scene.h"

namespace sb::viewer {

// The background every renderer clears to (BGR, 8-bit): dark, so that every colour of
// colour_map, shaded down to its floor, still stands out.
inline constexpr std::array<std::uint8_t, 3> kBackgroundBgr = {38, 32, 30};

struct OffscreenOptions {
  std::string device;       // substring of the Vulkan device name; empty: STICKBEND_DEVICE or by type
  bool validation = false;  // Khronos validation, errors counted (tests)
};

struct RenderStats {
  double milliseconds = 0;  // record, submit, wait and read back
};

class OffscreenRenderer {
 public:
  // Throws gpu::NoDeviceError when no Vulkan device with a graphics queue exists.
  static std::unique_ptr<OffscreenRenderer> create(const OffscreenOptions& options = {});
  ~OffscreenRenderer();
  OffscreenRenderer(const OffscreenRenderer&) = delete;
  OffscreenRenderer& operator=(const OffscreenRenderer&) = delete;

  // The scene seen by `camera` in a width x height CV_8UC3 BGR image.
  cv::Mat render(const DrawScene& scene, const Camera& camera, int width, int height, RenderStats* stats = nullptr);

  const std::string& device_name() const;
  std::size_t validation_error_count() const;
  std::string validation_messages() const;

  struct Impl;

 private:
  explicit OffscreenRenderer(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

// A vertical colour bar at the right edge, labelled 0 .. max_value in `unit`, drawn into a BGR
// image; the rectangle it covers is returned (tests leave it out of their checks).
cv::Rect draw_legend(cv::Mat& image, double max_value, const std::string& title = "deflection",
                     const std::string& unit = "mm");

// The legend of a colouring: deflection in mm, strain in mm/m (1e-3, what a stick reaches).
struct LegendScale {
  std::string title;
  std::string unit;
  double max_value = 0;
};
LegendScale legend_scale(bool strain, double max_deflection_m, double max_strain);

}  // namespace sb::viewer
