// The window of `stickbend live` (live_window.h): the frame loop and its Dear ImGui panels, in
// the window, swapchain and mesh renderer of window_loop.h that `view` uses too. Each display
// frame reads one snapshot; the camera images and the mesh are rebuilt only when its version
// changes.
//
// Layout, top to bottom: a status line; then, while armed, both camera images as large as they
// fit, otherwise the Shot panel (the frame shown, its angles, the peak, the bend plot, the colour
// scale and camera thumbnails) beside the 3D view; and the Session table across the bottom.
#include "viewer/live_window.h"

#include <imgui.h>

#include <algorithm>
#include <cstdio>
#include <ostream>

#include "viewer/offscreen.h"
#include "viewer/result.h"
#include "viewer/scene.h"
#include "viewer/view_input.h"
#include "viewer/view_panels.h"
#include "viewer/window_loop.h"

namespace sb::viewer {
namespace {

// At most 20 display frames a second while armed (the cameras), 8 while a shot is processed
// (a frame or two of bend a second): on lavapipe every frame drawn is CPU time taken from the
// processing the coach waits for.
constexpr double kArmedPeriodS = 1.0 / 20, kProcessingPeriodS = 1.0 / 8;
constexpr float kMargin = 10;
constexpr float kStatusHeight = 34;
constexpr ImGuiWindowFlags kFixed = ImGuiWindowFlags_NoMove | ImGuiWindowFlags_NoResize | ImGuiWindowFlags_NoCollapse;
const ImVec4 kAbColour(0.35f, 0.67f, 1, 1);  // the bend plot's A-B and A-C colours
const ImVec4 kAcColour(1, 0.55f, 0.24f, 1);

struct LiveLayout {
  float width = 0, height = 0;
  float middle_top = 0, middle_height = 0;  // between the status line and the session table
  float session_height = 0;
  float shot_width = 0;  // the Shot panel, beside the 3D view
  PixelRect scene;
};

LiveLayout layout_live(PixelSize window, std::size_t session_rows) {
  LiveLayout l;
  l.width = static_cast<float>(window.width);
  l.height = static_cast<float>(window.height);
  // Title bar, header row and one 17 px row a shot, up to 25% of the window (then it scrolls).
  const float rows = static_cast<float>(std::max<std::size_t>(session_rows, 1));
  l.session_height = std::clamp(64 + 17 * rows, 100.0f, std::max(100.0f, l.height * 0.25f));
  l.middle_top = kStatusHeight + kMargin;
  l.middle_height = std::max(50.0f, l.height - l.middle_top - l.session_height - 2 * kMargin);
  l.shot_width = std::min(470.0f, l.width * 0.42f);
  const float scene_x = kMargin + l.shot_width + kMargin;
  l.scene = {static_cast<std::int32_t>(scene_x), static_cast<std::int32_t>(l.middle_top),
             {static_cast<std::uint32_t>(std::max(1.0f, l.width - scene_x - kMargin)),
              static_cast<std::uint32_t>(l.middle_height)}};
  return l;
}

float image_aspect(PixelSize image) {
  return image.height ? static_cast<float>(image.width) / static_cast<float>(image.height) : 4.0f / 3;
}

// Dummy items for the two camera images side by side, as large as `avail` allows; where the
// renderer blits them.
std::array<PixelRect, 2> camera_places(const std::array<PixelSize, 2>& images, ImVec2 avail, bool labels) {
  std::array<PixelRect, 2> rects{};
  const float label_h = labels ? ImGui::GetTextLineHeightWithSpacing() : 0;
  std::array<ImVec2, 2> sizes;
  for (std::size_t c = 0; c < 2; ++c) {
    const float aspect = image_aspect(images[c]);
    const float w = std::max(1.0f, std::min(avail.x / 2 - 6, (avail.y - label_h) * aspect));
    sizes[c] = ImVec2(w, std::max(1.0f, w / aspect));
  }
  // Centred when the height limits them.
  const float spare = avail.x - sizes[0].x - sizes[1].x - ImGui::GetStyle().ItemSpacing.x;
  if (spare > 2) ImGui::SetCursorPosX(ImGui::GetCursorPosX() + spare / 2);
  for (int c = 0; c < 2; ++c) {
    const ImVec2 size = sizes[static_cast<std::size_t>(c)];
    if (c == 1) ImGui::SameLine();
    ImGui::BeginGroup();
    if (labels) ImGui::TextUnformatted(c == 0 ? "left camera" : "right camera");
    ImGui::Dummy(size);
    const ImVec2 min = ImGui::GetItemRectMin();
    ImGui::EndGroup();
    rects[static_cast<std::size_t>(c)] = {static_cast<std::int32_t>(min.x), static_cast<std::int32_t>(min.y),
                                          {static_cast<std::uint32_t>(size.x), static_cast<std::uint32_t>(size.y)}};
  }
  return rects;
}

void status_line(const LiveSnapshot& snap, const LiveLayout& layout) {
  ImGui::SetNextWindowPos(ImVec2(0, 0), ImGuiCond_Always);
  ImGui::SetNextWindowSize(ImVec2(layout.width, kStatusHeight), ImGuiCond_Always);
  ImGui::Begin("##status", nullptr, kFixed | ImGuiWindowFlags_NoTitleBar | ImGuiWindowFlags_NoScrollbar);
  ImGui::SetWindowFontScale(1.3f);
  const ImVec4 colour = snap.armed ? ImVec4(0.45f, 0.95f, 0.45f, 1) : ImVec4(1, 1, 1, 1);
  ImGui::TextColored(colour, "%s", snap.status.empty() ? "(no status)" : snap.status.c_str());
  ImGui::SetWindowFontScale(1.0f);
  const char* keys = "T / Space: trigger    Q / Esc: quit";
  ImGui::SameLine(std::max(ImGui::GetCursorPosX() + 20, layout.width - ImGui::CalcTextSize(keys).x - 16));
  ImGui::TextDisabled("%s", keys);
  ImGui::End();
}

std::optional<LiveFrameAngles> angles_of(const LiveSnapshot& snap, int frame) {
  for (auto it = snap.angles.rbegin(); it != snap.angles.rend(); ++it) {
    if (it->frame == frame) return *it;
  }
  return std::nullopt;
}

// The Shot panel; returns where the camera thumbnails go.
std::array<PixelRect, 2> shot_panel(const LiveSnapshot& snap, const LiveLayout& layout, double max_deflection,
                                    const std::array<PixelSize, 2>& images) {
  ImGui::SetNextWindowPos(ImVec2(kMargin, layout.middle_top), ImGuiCond_Always);
  ImGui::SetNextWindowSize(ImVec2(layout.shot_width, layout.middle_height), ImGuiCond_Always);
  ImGui::Begin("Shot", nullptr, kFixed | ImGuiWindowFlags_NoScrollbar);
  ImGui::SetWindowFontScale(1.5f);
  if (snap.frame < 0 || snap.positions.empty()) {
    ImGui::TextDisabled("no frame processed yet");
  } else {
    ImGui::Text("Frame %d", snap.frame);
    const auto a = angles_of(snap, snap.frame);
    if (a && a->ok) {
      ImGui::TextColored(kAbColour, "A-B %6.2f deg", a->angle_ab_deg);
      ImGui::SameLine();
      ImGui::TextColored(kAcColour, "   A-C %6.2f deg", a->angle_ac_deg);
    } else {
      ImGui::TextDisabled("angles not measured");
    }
  }
  ImGui::SetWindowFontScale(1.0f);
  ImGui::Spacing();
  // The peak: what the coach looks for, in a framed block.
  ImGui::PushStyleColor(ImGuiCol_ChildBg, snap.peak ? ImVec4(0.30f, 0.22f, 0.05f, 1) : ImVec4(0.12f, 0.12f, 0.14f, 1));
  ImGui::BeginChild("peak", ImVec2(0, 2 * 2 * ImGui::GetTextLineHeightWithSpacing() + 14), true,
                    ImGuiWindowFlags_NoScrollbar);
  ImGui::SetWindowFontScale(2.0f);
  if (snap.peak) {
    ImGui::TextColored(ImVec4(1, 0.86f, 0.25f, 1), "Peak: frame %d", snap.peak->frame);
    ImGui::TextColored(kAbColour, "A-B %.2f deg", snap.peak->angle_ab_deg);
    ImGui::SameLine();
    ImGui::TextColored(kAcColour, " A-C %.2f deg", snap.peak->angle_ac_deg);
  } else {
    ImGui::TextDisabled("Peak: not yet");
  }
  ImGui::SetWindowFontScale(1.0f);
  ImGui::EndChild();
  ImGui::PopStyleColor();
  ImGui::Spacing();

  std::vector<AngleSample> samples;
  for (const LiveFrameAngles& a : snap.angles) {
    if (a.ok) samples.push_back({a.frame, a.angle_ab_deg, a.angle_ac_deg});
  }
  // The plot takes what the thumbnails below it (at the panel's width) leave, within 80..160 px;
  // below it go its caption, the frame count and the colour scale.
  const bool thumbnails = !snap.left.empty() || !snap.right.empty();
  const ImVec2 avail = ImGui::GetContentRegionAvail();
  const float below = 4 * ImGui::GetTextLineHeightWithSpacing() + 8;
  const float thumbnails_h = thumbnails ? (avail.x / 2 - 6) / image_aspect(images[0]) + 8 : 0;
  AnglePlotOptions plot;
  plot.height = std::clamp(avail.y - below - thumbnails_h, 80.0f, 160.0f);
  plot.empty_text = "no angles yet";
  if (snap.peak) plot.peak_frame = snap.peak->frame;
  angle_plot(samples, snap.frame, plot);
  ImGui::Text("%zu frames processed", snap.angles.size());
  legend_bar(legend_scale(false, max_deflection, 0));
  std::array<PixelRect, 2> rects{};
  if (thumbnails) {
    ImGui::Spacing();
    const ImVec2 left = ImGui::GetContentRegionAvail();
    if (left.y > 40) rects = camera_places(images, left, false);
  }
  ImGui::End();
  return rects;
}

// While armed: both cameras, large.
std::array<PixelRect, 2> cameras_panel(const LiveSnapshot& snap, const LiveLayout& layout,
                                       const std::array<PixelSize, 2>& images) {
  ImGui::SetNextWindowPos(ImVec2(kMargin, layout.middle_top), ImGuiCond_Always);
  ImGui::SetNextWindowSize(ImVec2(layout.width - 2 * kMargin, layout.middle_height), ImGuiCond_Always);
  ImGui::Begin("Cameras", nullptr, kFixed | ImGuiWindowFlags_NoScrollbar);
  std::array<PixelRect, 2> rects{};
  if (snap.left.empty() && snap.right.empty()) {
    ImGui::TextDisabled("no camera images yet");
  } else {
    rects = camera_places(images, ImGui::GetContentRegionAvail(), true);
  }
  ImGui::End();
  return rects;
}

void session_panel(const LiveSnapshot& snap, const LiveLayout& layout) {
  ImGui::SetNextWindowPos(ImVec2(kMargin, layout.height - layout.session_height - kMargin), ImGuiCond_Always);
  ImGui::SetNextWindowSize(ImVec2(layout.width - 2 * kMargin, layout.session_height), ImGuiCond_Always);
  ImGui::Begin("Session", nullptr, kFixed | ImGuiWindowFlags_NoScrollbar);
  constexpr ImGuiTableFlags flags = ImGuiTableFlags_Borders | ImGuiTableFlags_RowBg | ImGuiTableFlags_ScrollY |
                                    ImGuiTableFlags_SizingStretchProp;
  // As tall as its rows (17 px each with the header), scrolling once the panel is full.
  const float rows_height = 17.0f * static_cast<float>(snap.session.size() + 1) + 1;
  if (ImGui::BeginTable("shots", 8, flags, ImVec2(0, std::min(ImGui::GetContentRegionAvail().y, rows_height)))) {
    ImGui::TableSetupScrollFreeze(0, 1);
    for (const char* name : {"Shot", "Time", "State", "Frames", "Max A-B", "Max A-C", "Peak frame", "Latency"}) {
      ImGui::TableSetupColumn(name, ImGuiTableColumnFlags_None, name[0] == 'S' && name[1] == 't' ? 3.0f : 1.0f);
    }
    ImGui::TableHeadersRow();
    for (const LiveShotRow& row : snap.session) {
      ImGui::TableNextRow();
      ImGui::TableNextColumn();
      ImGui::Text("%04d", row.number);
      ImGui::TableNextColumn();
      ImGui::TextUnformatted(row.time.c_str());
      ImGui::TableNextColumn();
      if (row.state.rfind("failed", 0) == 0) {
        ImGui::TextColored(ImVec4(1, 0.4f, 0.4f, 1), "%s", row.state.c_str());
      } else {
        ImGui::TextUnformatted(row.state.c_str());
      }
      ImGui::TableNextColumn();
      ImGui::Text("%d", row.frames);
      ImGui::TableNextColumn();
      ImGui::Text("%.2f deg", row.max_angle_ab_deg);
      ImGui::TableNextColumn();
      ImGui::Text("%.2f deg", row.max_angle_ac_deg);
      ImGui::TableNextColumn();
      if (row.peak_frame >= 0) {
        ImGui::Text("%d", row.peak_frame);
      } else {
        ImGui::TextDisabled("-");
      }
      ImGui::TableNextColumn();
      if (row.latency_s >= 0) {
        ImGui::Text("%.2f s", row.latency_s);
      } else {
        ImGui::TextDisabled("-");
      }
    }
    // The newest shot (the last row) stays in view unless the user scrolled up.
    if (ImGui::GetScrollY() >= ImGui::GetScrollMaxY() - 1) ImGui::SetScrollHereY(1.0f);
    ImGui::EndTable();
  }
  if (snap.session.empty()) ImGui::TextDisabled("no shots yet");
  ImGui::End();
}

// The mesh of the snapshot coloured by deflection from its rest shape (fitted at the grip, as
// `view` does); grey without a matching rest shape. `max_deflection` and `bounds` grow by it.
DrawScene live_scene(const LiveSnapshot& snap, double& max_deflection, Bounds& bounds) {
  DrawScene scene;
  if (snap.armed || snap.positions.empty()) return scene;
  for (const Triangle& t : snap.triangles) {
    for (const auto v : t) {
      if (v < 0 || static_cast<std::size_t>(v) >= snap.positions.size()) return scene;  // not this frame's mesh
    }
  }
  TriangleMesh mesh;
  mesh.vertices = snap.positions;
  mesh.triangles = snap.triangles;
  std::vector<double> deflection;
  if (snap.rest_positions.size() == snap.positions.size()) {
    TriangleMesh rest;
    rest.vertices = snap.rest_positions;
    rest.triangles = snap.triangles;
    deflection = deflection_from_rest(mesh, rest, grip_vertices(rest));
    for (const double d : deflection) max_deflection = std::max(max_deflection, d);
  }
  scene.mesh = make_draw_mesh(mesh, deflection, std::max(max_deflection, 1e-3));
  bounds.add(mesh);
  return scene;
}

}  // namespace

LiveWindowReport run_live_window(const LiveWindowOptions& options, const std::function<LiveSnapshot()>& snapshot,
                                 const std::function<void(LiveCommand)>& command,
                                 const std::function<bool()>& keep_open, std::ostream& log) {
  WindowLoop window({"stickbend live", options.width, options.height, options.device, options.validation});
  ViewState view_state;  // the orbit camera of the 3D view
  DrawScene scene;
  Bounds bounds;  // what the camera frames: the shot so far, with room
  double max_deflection = 0;  // over the shot's frames shown so far
  bool have_version = false;
  std::uint64_t version = 0;
  bool armed = true;
  while (window.open()) {
    window.wait_events(armed ? kArmedPeriodS : kProcessingPeriodS);
    if (keep_open && !keep_open()) break;
    const LiveSnapshot snap = snapshot();
    armed = snap.armed;
    ViewRenderer& renderer = window.renderer();
    if (!have_version || snap.version != version) {
      if (snap.armed || snap.positions.empty()) {
        max_deflection = 0;  // a new shot starts its own colour scale and camera
        bounds = Bounds{};
      }
      // The camera frames the shot's frames so far with room to spare, and is refitted (to the
      // union, grown by a quarter) only when a frame leaves that room.
      Bounds frame_bounds;
      scene = live_scene(snap, max_deflection, frame_bounds);
      if (!frame_bounds.empty() && (bounds.empty() || (frame_bounds.min.array() < bounds.min.array()).any() ||
                                    (frame_bounds.max.array() > bounds.max.array()).any())) {
        if (!bounds.empty()) {
          frame_bounds.min = frame_bounds.min.cwiseMin(bounds.min);
          frame_bounds.max = frame_bounds.max.cwiseMax(bounds.max);
        }
        const Eigen::Vector3d centre = (frame_bounds.min + frame_bounds.max) / 2;
        const Eigen::Vector3d half = (frame_bounds.max - frame_bounds.min) / 2 * 1.25;
        bounds.min = centre - half;
        bounds.max = centre + half;
        view_state.camera_fitted = false;
      }
      window.wait_for_last_frame();  // the staging buffers are free
      if (snap.left.empty() && snap.right.empty()) {
        renderer.clear_camera_images();
      } else {
        // One camera without an image yet: black in its place.
        const cv::Mat& some = snap.left.empty() ? snap.right : snap.left;
        const cv::Mat black = cv::Mat::zeros(some.size(), some.type());
        renderer.set_camera_images(snap.left.empty() ? black : snap.left, snap.right.empty() ? black : snap.right);
      }
      version = snap.version;
      have_version = true;
    }
    const LiveLayout layout = layout_live(window.extent(), snap.session.size());
    if (!view_state.camera_fitted && !bounds.empty() && !snap.armed) {
      fit_camera(bounds, view_state, static_cast<double>(layout.scene.size.width) / layout.scene.size.height);
    }
    const LiveKeys keys = live_keys();
    if (keys.trigger && command) command(LiveCommand::trigger);
    if (keys.quit) {
      if (command) command(LiveCommand::quit);
      break;
    }
    if (!snap.armed) apply_mouse(view_state, layout.scene);

    window.new_imgui_frame();
    ImGui::NewFrame();
    status_line(snap, layout);
    const std::array<PixelSize, 2> images = renderer.camera_image_sizes();
    const std::array<PixelRect, 2> camera_rects =
        snap.armed ? cameras_panel(snap, layout, images) : shot_panel(snap, layout, max_deflection, images);
    session_panel(snap, layout);
    ImGui::Render();

    const bool take_screenshot = options.screenshot && (!options.screenshot_when || options.screenshot_when(snap));
    const bool show_cameras = !snap.left.empty() || !snap.right.empty();
    const FrameView view{orbit_camera(view_state.target, view_state.distance, view_state.yaw_deg, view_state.pitch_deg),
                         snap.armed ? PixelRect{0, 0, {1, 1}} : layout.scene, show_cameras, camera_rects,
                         take_screenshot};
    if (!window.draw(scene, view)) continue;
    if (take_screenshot) {
      window.save_screenshot(*options.screenshot);
      log << "screenshot after " << window.frames_drawn() << " drawn frames: " << options.screenshot->string() << "\n";
      break;
    }
  }
  return window.report<LiveWindowReport>();
}

}  // namespace sb::viewer
