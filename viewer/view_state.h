// The plain data `stickbend view` passes between its parts, one way each frame: window.cpp (the
// loop) owns it, view_input and view_panels change the state, view_panels lays out the window,
// view_renderer draws from both. Free of GLFW, ImGui and Vulkan.
#pragma once

#include <Eigen/Core>

#include <cstddef>
#include <cstdint>

#include "viewer/scene.h"

namespace sb::viewer {

// Pixels of the window (the swapchain image), as Vulkan's offset and extent count them.
struct PixelSize {
  std::uint32_t width = 0;
  std::uint32_t height = 0;
};
struct PixelRect {
  std::int32_t x = 0;
  std::int32_t y = 0;
  PixelSize size;
};

// Where things go: the Result panel on the left, the camera images below the 3D view on the right.
struct ViewLayout {
  float width = 0, height = 0;  // the window
  float left_width = 0;         // the Result panel
  bool show_cameras = false;
  float cameras_height = 0;     // the Cameras panel, 0 without it
  PixelRect scene;              // the 3D view
};

// Playback and camera state: plain data the keys, the mouse and the panels edit.
struct ViewState {
  std::size_t position = 0;  // index into ResultIndex::frames
  bool playing = false;
  double speed_fps = 10;
  double play_clock = 0;
  double yaw_deg = 0, pitch_deg = 0, distance = 3;
  Eigen::Vector3d target = Eigen::Vector3d::Zero();
  ViewPreset preset = ViewPreset::orbit;  // what fitting the camera aims for
  bool show_help = true;
  bool ghost = false;  // the rest shape's edges
  bool cloud = true;   // the frame's point cloud, where OUT/clouds has one
  bool curve = true;   // the fitted shaft axis, where curves.csv has the frame
  bool strain = false; // colour by strain instead of deflection
  bool project = true; // the mesh drawn over the camera images
  bool camera_fitted = false;
};

}  // namespace sb::viewer
