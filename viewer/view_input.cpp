// ImGui's view of GLFW's events: ImGui 1.86 indexes keys by GLFW key code, hence glfw3.h.
#include "viewer/view_input.h"

#define GLFW_INCLUDE_NONE
#include <GLFW/glfw3.h>
#include <imgui.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>
#include <utility>

namespace sb::viewer {

bool apply_input(ViewState& state, std::size_t frame_count, const PixelRect& scene) {
  bool quit = false;
  if (!ImGui::GetIO().WantCaptureKeyboard) {
    if (ImGui::IsKeyPressed(GLFW_KEY_SPACE)) state.playing = !state.playing;
    if (ImGui::IsKeyPressed(GLFW_KEY_RIGHT) && state.position + 1 < frame_count) ++state.position;
    if (ImGui::IsKeyPressed(GLFW_KEY_LEFT) && state.position > 0) --state.position;
    if (ImGui::IsKeyPressed(GLFW_KEY_HOME)) state.position = 0;
    if (ImGui::IsKeyPressed(GLFW_KEY_END) && frame_count > 0) state.position = frame_count - 1;
    if (ImGui::IsKeyPressed(GLFW_KEY_KP_ADD) || ImGui::IsKeyPressed(GLFW_KEY_EQUAL)) state.speed_fps = std::min(275.0, state.speed_fps * 1.5);
    if (ImGui::IsKeyPressed(GLFW_KEY_KP_SUBTRACT) || ImGui::IsKeyPressed(GLFW_KEY_MINUS)) state.speed_fps = std::max(0.5, state.speed_fps / 1.5);
    if (ImGui::IsKeyPressed(GLFW_KEY_H)) state.show_help = !state.show_help;
    if (ImGui::IsKeyPressed(GLFW_KEY_G)) state.ghost = !state.ghost;
    if (ImGui::IsKeyPressed(GLFW_KEY_P)) state.cloud = !state.cloud;
    if (ImGui::IsKeyPressed(GLFW_KEY_C)) state.curve = !state.curve;
    if (ImGui::IsKeyPressed(GLFW_KEY_S)) state.strain = !state.strain;
    if (ImGui::IsKeyPressed(GLFW_KEY_M)) state.project = !state.project;
    if (ImGui::IsKeyPressed(GLFW_KEY_ESCAPE) || ImGui::IsKeyPressed(GLFW_KEY_Q)) quit = true;
    const std::array<std::pair<int, ViewPreset>, 3> presets = {
        {{GLFW_KEY_1, ViewPreset::front}, {GLFW_KEY_2, ViewPreset::side}, {GLFW_KEY_3, ViewPreset::orbit}}};
    for (const auto& [key, p] : presets) {
      if (ImGui::IsKeyPressed(key)) state.preset = p, state.camera_fitted = false;
    }
    if (ImGui::IsKeyPressed(GLFW_KEY_R)) state.camera_fitted = false;
  }
  apply_mouse(state, scene);
  return quit;
}

void apply_mouse(ViewState& state, const PixelRect& scene) {
  const ImGuiIO& io = ImGui::GetIO();
  if (!io.WantCaptureMouse) {
    const bool pan = ImGui::IsMouseDragging(ImGuiMouseButton_Right) ||
                     (ImGui::IsMouseDragging(ImGuiMouseButton_Left) && io.KeyShift);
    if (pan) {
      const Camera c = orbit_camera(state.target, state.distance, state.yaw_deg, state.pitch_deg);
      const Eigen::Vector3d f = (c.target - c.eye).normalized();
      const Eigen::Vector3d right = Eigen::Vector3d(0, 1, 0).cross(f).normalized();
      const Eigen::Vector3d down = f.cross(right);
      const double scale = state.distance / scene.size.height;
      state.target -= scale * (io.MouseDelta.x * right + io.MouseDelta.y * down);
    } else if (ImGui::IsMouseDragging(ImGuiMouseButton_Left)) {
      state.yaw_deg += io.MouseDelta.x * 0.4;
      state.pitch_deg = std::clamp(state.pitch_deg + io.MouseDelta.y * 0.4, -85.0, 85.0);
    }
    if (io.MouseWheel != 0) state.distance *= std::pow(0.9, io.MouseWheel);
  }
}

LiveKeys live_keys() {
  LiveKeys keys;
  if (ImGui::GetIO().WantCaptureKeyboard) return keys;
  keys.trigger = ImGui::IsKeyPressed(GLFW_KEY_T) || ImGui::IsKeyPressed(GLFW_KEY_SPACE);
  keys.quit = ImGui::IsKeyPressed(GLFW_KEY_Q) || ImGui::IsKeyPressed(GLFW_KEY_ESCAPE);
  return keys;
}

void advance_playback(ViewState& state, double dt, std::size_t frame_count) {
  if (state.playing && frame_count > 1) {
    state.play_clock += dt * state.speed_fps;
    while (state.play_clock >= 1) {
      state.play_clock -= 1;
      state.position = (state.position + 1) % frame_count;
    }
  }
  if (frame_count > 0) state.position = std::min(state.position, frame_count - 1);
}

void fit_camera(const Bounds& bounds, ViewState& state, double aspect) {
  const Camera c = frame_camera(bounds, state.preset, aspect);
  state.target = c.target;
  state.distance = (c.eye - c.target).norm();
  const Eigen::Vector3d f = (c.target - c.eye).normalized();
  state.pitch_deg = std::asin(std::clamp(f.y(), -1.0, 1.0)) * 180.0 / std::numbers::pi;
  state.yaw_deg = std::atan2(f.x(), f.z()) * 180.0 / std::numbers::pi;
  state.camera_fitted = true;
}

}  // namespace sb::viewer
