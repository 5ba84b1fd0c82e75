#include "viewer/view_panels.h"

#include <imgui.h>

#include <algorithm>
#include <cstdio>

#include "viewer/offscreen.h"

namespace sb::viewer {
namespace {

void help_panel() {
  ImGui::TextUnformatted(
      "Space        play / pause\n"
      "Left, Right  step one frame\n"
      "Home, End    first / last frame\n"
      "+, -         playback speed\n"
      "mouse left   orbit\n"
      "mouse right  pan (or Shift + left)\n"
      "wheel        zoom\n"
      "1, 2, 3      front / side / orbit view\n"
      "R            fit the camera to the stick\n"
      "G            rest shape ghost on / off\n"
      "P            point cloud on / off\n"
      "C            fitted curve on / off\n"
      "S            colour by strain / deflection\n"
      "M            mesh on the camera images on / off\n"
      "H            show / hide this help\n"
      "Esc, Q       quit");
}

}  // namespace

void angle_plot(const std::vector<AngleSample>& angles, int current_frame, const AnglePlotOptions& options) {
  const ImVec2 size(ImGui::GetContentRegionAvail().x, options.height);
  const ImVec2 p0 = ImGui::GetCursorScreenPos();
  ImGui::InvisibleButton("angle plot", size);
  ImDrawList* draw = ImGui::GetWindowDrawList();
  const ImVec2 p1(p0.x + size.x, p0.y + size.y);
  draw->AddRectFilled(p0, p1, IM_COL32(20, 20, 24, 255));
  draw->AddRect(p0, p1, IM_COL32(90, 90, 90, 255));
  if (angles.size() < 2) {
    draw->AddText(ImVec2(p0.x + 8, p0.y + 8), IM_COL32(200, 200, 200, 255), options.empty_text);
    return;
  }
  const int f0 = angles.front().frame, f1 = std::max(angles.back().frame, f0 + 1);
  double lo = 0, hi = 1;
  for (const AngleSample& a : angles) {
    lo = std::min({lo, a.angle_ab_deg, a.angle_ac_deg});
    hi = std::max({hi, a.angle_ab_deg, a.angle_ac_deg});
  }
  const auto to_screen = [&](double frame, double deg) {
    return ImVec2(p0.x + 4 + static_cast<float>((frame - f0) / (f1 - f0)) * (size.x - 8),
                  p1.y - 14 - static_cast<float>((deg - lo) / (hi - lo)) * (size.y - 30));
  };
  const std::array<ImU32, 2> colours = {IM_COL32(90, 170, 255, 255), IM_COL32(255, 140, 60, 255)};
  for (int series = 0; series < 2; ++series) {
    for (std::size_t i = 1; i < angles.size(); ++i) {
      const auto value = [&](const AngleSample& a) { return series == 0 ? a.angle_ab_deg : a.angle_ac_deg; };
      draw->AddLine(to_screen(angles[i - 1].frame, value(angles[i - 1])), to_screen(angles[i].frame, value(angles[i])),
                    colours[series], 1.5f);
    }
  }
  if (options.peak_frame) {
    const float px = to_screen(*options.peak_frame, 0).x;
    draw->AddLine(ImVec2(px, p0.y), ImVec2(px, p1.y), IM_COL32(255, 220, 60, 220), 2.0f);
  }
  const float x = to_screen(current_frame, 0).x;
  draw->AddLine(ImVec2(x, p0.y), ImVec2(x, p1.y), IM_COL32(255, 255, 255, 160), 1.0f);
  if (const auto max = angle_maximum(angles)) {
    const ImVec2 at = to_screen(max->frame_ac, max->angle_ac_deg);
    draw->AddCircleFilled(at, 4, colours[1]);
    char label[64];
    std::snprintf(label, sizeof label, "max A-C %.1f deg @ %d", max->angle_ac_deg, max->frame_ac);
    draw->AddText(ImVec2(std::min(at.x + 6, p1.x - 150), at.y), colours[1], label);
  }
  ImGui::TextColored(ImVec4(0.35f, 0.67f, 1, 1), "A-B");
  ImGui::SameLine();
  ImGui::TextColored(ImVec4(1, 0.55f, 0.24f, 1), "A-C");
  ImGui::SameLine();
  ImGui::TextUnformatted("bend angle (deg) over frames");
}

void legend_bar(const LegendScale& scale) {
  const ImVec2 p0 = ImGui::GetCursorScreenPos();
  const float w = ImGui::GetContentRegionAvail().x, h = 14;
  ImGui::InvisibleButton("legend", ImVec2(w, h));
  ImDrawList* draw = ImGui::GetWindowDrawList();
  constexpr int kSteps = 32;
  for (int i = 0; i < kSteps; ++i) {
    const auto c = colour_map((i + 0.5) / kSteps);
    const float x0 = p0.x + w * static_cast<float>(i) / kSteps, x1 = p0.x + w * static_cast<float>(i + 1) / kSteps;
    draw->AddRectFilled(ImVec2(x0, p0.y), ImVec2(x1, p0.y + h),
                        IM_COL32(c[0] * 255, c[1] * 255, c[2] * 255, 255));
  }
  ImGui::Text("%s: 0 .. %.2f %s", scale.title.c_str(), scale.max_value, scale.unit.c_str());
}

ViewLayout layout_view(PixelSize window, bool show_cameras) {
  ViewLayout l;
  l.width = static_cast<float>(window.width);
  l.height = static_cast<float>(window.height);
  l.left_width = std::min(430.0f, l.width * 0.4f);
  l.show_cameras = show_cameras;
  l.cameras_height = show_cameras ? std::min(260.0f, l.height * 0.33f) : 0.0f;
  l.scene = {static_cast<std::int32_t>(l.left_width + 20), 0,
             {static_cast<std::uint32_t>(std::max(1.0f, l.width - l.left_width - 20)),
              static_cast<std::uint32_t>(std::max(1.0f, l.height - (show_cameras ? l.cameras_height + 20 : 0.0f)))}};
  return l;
}

std::array<PixelRect, 2> draw_panels(const PanelContent& content, const ViewLayout& layout, ViewState& state) {
  const ResultCache& loaded = content.result;
  const LoadedFrame* shown = content.shown;
  const int current_frame = content.frame;
  const std::size_t count = loaded.index.frames.size();
  const float fw = layout.width, fh = layout.height, left_w = layout.left_width, cameras_h = layout.cameras_height;
  ImGui::NewFrame();
  ImGui::SetNextWindowPos(ImVec2(10, 10), ImGuiCond_Once);
  ImGui::SetNextWindowSize(ImVec2(left_w, fh - 20), ImGuiCond_Once);
  ImGui::Begin("Result");
  ImGui::TextWrapped("%s", loaded.index.dir.string().c_str());
  if (!loaded.error.empty()) ImGui::TextColored(ImVec4(1, 0.4f, 0.4f, 1), "%s", loaded.error.c_str());
  if (const std::string e = loaded.error_at(state.position); !e.empty()) {
    ImGui::TextColored(ImVec4(1, 0.4f, 0.4f, 1), "%s", e.c_str());
  }
  if (!content.status.empty()) ImGui::TextColored(ImVec4(1, 0.4f, 0.4f, 1), "%s", content.status.c_str());
  ImGui::Text("frame %d  (%zu of %zu with meshes)%s", current_frame, count ? state.position + 1 : 0, count,
              content.follow ? "  following" : "");
  if (ImGui::Button(state.playing ? "Pause" : "Play")) state.playing = !state.playing;
  ImGui::SameLine();
  if (ImGui::Button("<") && state.position > 0) --state.position;
  ImGui::SameLine();
  if (ImGui::Button(">") && state.position + 1 < count) ++state.position;
  ImGui::SameLine();
  float speed = static_cast<float>(state.speed_fps);
  ImGui::SetNextItemWidth(-1);
  if (ImGui::SliderFloat("##speed", &speed, 0.5f, 275.0f, "%.1f frames/s", ImGuiSliderFlags_Logarithmic)) state.speed_fps = speed;
  int scrub = static_cast<int>(state.position);
  ImGui::SetNextItemWidth(-1);
  if (ImGui::SliderInt("##frame", &scrub, 0, std::max(0, static_cast<int>(count) - 1), "position %d")) {
    state.position = static_cast<std::size_t>(scrub);
  }
  angle_plot(loaded.index.angles, current_frame);
  if (const auto max = angle_maximum(loaded.index.angles)) {
    ImGui::Text("maximum bend%s: A-B %.1f deg (frame %d), A-C %.1f deg (frame %d)", content.follow ? " so far" : "",
                max->angle_ab_deg, max->frame_ab, max->angle_ac_deg, max->frame_ac);
  }
  int colour_by = state.strain ? 1 : 0;
  ImGui::TextUnformatted("colour (S):");
  ImGui::SameLine();
  ImGui::RadioButton("deflection", &colour_by, 0);
  ImGui::SameLine();
  ImGui::RadioButton("strain", &colour_by, 1);
  state.strain = colour_by == 1;
  legend_bar(legend_scale(state.strain, loaded.max_deflection, loaded.max_strain));
  ImGui::Checkbox("rest shape ghost (G)", &state.ghost);
  ImGui::SameLine();
  ImGui::Checkbox("point cloud (P)", &state.cloud);
  ImGui::Checkbox("fitted curve (C)", &state.curve);
  ImGui::SameLine();
  ImGui::Checkbox("mesh on cameras (M)", &state.project);
  if (!loaded.tets_error.empty()) ImGui::TextColored(ImVec4(1, 0.4f, 0.4f, 1), "%s", loaded.tets_error.c_str());
  if (shown) {
    if (!shown->cloud_error.empty()) {
      ImGui::TextColored(ImVec4(1, 0.4f, 0.4f, 1), "%s", shown->cloud_error.c_str());
    } else if (!shown->cloud) {
      ImGui::TextDisabled("no point cloud for this frame");
    }
    if (!shown->strain_error.empty()) {
      ImGui::TextColored(ImVec4(1, 0.4f, 0.4f, 1), "%s", shown->strain_error.c_str());
    } else if (state.strain && shown->strain.empty()) {
      ImGui::TextDisabled("no strain for this frame (grey): OUT/strain/ or template/volume.ele is missing");
    }
    if (!shown->curve) ImGui::TextDisabled("no fitted curve for this frame");
  }
  ImGui::End();

  if (state.show_help) {
    ImGui::SetNextWindowPos(ImVec2(fw - 10, 10), ImGuiCond_Once, ImVec2(1, 0));
    ImGui::Begin("Help (H)", &state.show_help, ImGuiWindowFlags_AlwaysAutoResize);
    help_panel();
    ImGui::End();
  }
  // The camera images are copied over the swapchain image after the pass, into the space
  // this panel keeps free (the Vulkan backend of this ImGui has no user textures).
  std::array<PixelRect, 2> camera_rects{};
  if (layout.show_cameras) {
    ImGui::SetNextWindowPos(ImVec2(left_w + 20, fh - cameras_h - 10), ImGuiCond_Always);
    ImGui::SetNextWindowSize(ImVec2(fw - left_w - 30, cameras_h), ImGuiCond_Always);
    ImGui::Begin("Cameras", nullptr, ImGuiWindowFlags_NoMove | ImGuiWindowFlags_NoResize | ImGuiWindowFlags_NoScrollbar);
    if (!content.shot_error.empty()) {
      ImGui::TextColored(ImVec4(1, 0.4f, 0.4f, 1), "%s", content.shot_error.c_str());
    } else {
      const ImVec2 avail = ImGui::GetContentRegionAvail();
      for (int c = 0; c < 2; ++c) {
        const PixelSize image = content.camera_images[c];
        const float aspect_img = image.height ? static_cast<float>(image.width) / static_cast<float>(image.height) : 1.1f;
        const float w = std::min(avail.x / 2 - 6, avail.y * aspect_img);
        const ImVec2 size(std::max(1.0f, w), std::max(1.0f, w / aspect_img));
        if (c == 1) ImGui::SameLine();
        ImGui::Dummy(size);
        const ImVec2 min = ImGui::GetItemRectMin();
        camera_rects[c] = {static_cast<std::int32_t>(min.x), static_cast<std::int32_t>(min.y),
                           {static_cast<std::uint32_t>(size.x), static_cast<std::uint32_t>(size.y)}};
      }
    }
    ImGui::End();
  }
  ImGui::Render();
  return camera_rects;
}

}  // namespace sb::viewer
