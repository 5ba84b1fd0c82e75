#include "viewer/commands.h"

#include <iostream>
#include <memory>

#include "viewer/render_command.h"
#include "viewer/result.h"
#include "viewer/window.h"

namespace sb::viewer {
namespace {
void add_render_command(CLI::App& app, const std::string& device) {
  auto job = std::make_shared<RenderJob>();
  auto all = std::make_shared<bool>(false);
  auto frame = std::make_shared<int>(0);
  auto size = std::make_shared<std::string>("1280x720");
  auto view = std::make_shared<std::string>("front");
  auto colour = std::make_shared<std::string>("deflection");
  CLI::App* cmd = app.add_subcommand("render", "Draw a result off-screen into PNG images (no window system needed)");
  cmd->add_option("result", job->result, "OUT of `stickbend process` (or a synthetic SHOT: its truth/ is drawn)")
      ->required();
  auto* frame_opt = cmd->add_option("--frame", *frame, "frame number to draw into the PNG given by --out");
  auto* all_opt = cmd->add_flag("--all", *all, "draw every frame into the directory --out (NNNNNN.png, render.mp4)");
  frame_opt->excludes(all_opt);
  cmd->add_option("--out", job->out, "a .png with --frame, a directory with --all")->required();
  cmd->add_option("--size", *size, "image size WIDTHxHEIGHT")->capture_default_str();
  cmd->add_option("--view", *view, "camera: front (as camera 0 sees it), side, orbit")
      ->check(CLI::IsMember({"front", "side", "orbit"}))
      ->capture_default_str();
  cmd->add_flag("!--no-legend", job->legend, "leave out the colour legend");
  cmd->add_flag("--ghost", job->ghost, "draw the rest shape's edges, fitted onto each frame at the grip");
  cmd->add_flag("--cloud", job->cloud, "draw each frame's point cloud (OUT/clouds/NNNNNN.ply) where there is one");
  cmd->add_flag("--curve", job->curve, "draw each frame's fitted shaft axis (OUT/curves.csv) where there is one");
  cmd->add_option("--colour", *colour, "colour the mesh by deflection from rest or by strain (OUT/strain/)")
      ->check(CLI::IsMember({"deflection", "strain"}))
      ->capture_default_str();
  cmd->add_flag("!--no-mp4", job->mp4, "with --all, write no render.mp4");
  cmd->callback([job, all, frame, frame_opt, size, view, colour, &device] {
    if (!*all && frame_opt->count() == 0) throw CLI::ValidationError("render", "give --frame K or --all");
    if (*frame_opt) job->frame = *frame;
    std::tie(job->width, job->height) = parse_size(*size);
    job->view = parse_view(*view);
    job->strain = parse_colour(*colour) == ColourBy::strain;
    job->device = device;
    run_render(*job, std::cout);
  });
}


void add_view_command(CLI::App& app, const std::string& device) {
  auto options = std::make_shared<ViewOptions>();
  auto size = std::make_shared<std::string>("1280x800");
  auto screenshot = std::make_shared<std::string>();
  auto colour = std::make_shared<std::string>("deflection");
  CLI::App* cmd = app.add_subcommand("view", "Play a result in a window (GLFW + Vulkan, Dear ImGui panels)");
  cmd->add_option("result", options->result, "OUT of `stickbend process` (or a synthetic SHOT: its truth/ is shown)")
      ->required();
  cmd->add_option("--shot", options->shot, "the shot directory, for its two camera images");
  cmd->add_flag("--follow", options->follow, "re-scan OUT for new frames while `stickbend process` writes it");
  cmd->add_option("--size", *size, "window size WIDTHxHEIGHT")->capture_default_str();
  cmd->add_flag("--play", options->play, "start playing");
  cmd->add_option("--frame", options->start_frame, "the frame number to show first");
  cmd->add_flag("--ghost", options->ghost, "start with the rest shape ghost on (key G)");
  cmd->add_option("--colour", *colour, "start colouring by deflection or strain (key S)")
      ->check(CLI::IsMember({"deflection", "strain"}))
      ->capture_default_str();
  cmd->add_option("--screenshot", *screenshot, "save the window after --frames frames as a PNG, then close");
  cmd->add_option("--frames", options->frames, "close after this many frames (0: when the window is closed)")
      ->check(CLI::NonNegativeNumber);
  cmd->callback([options, size, screenshot, colour, &device] {
    std::tie(options->width, options->height) = parse_size(*size);
    options->strain = parse_colour(*colour) == ColourBy::strain;
    if (!screenshot->empty()) options->screenshot = *screenshot;
    options->device = device;
    const ViewReport report = run_view(*options, std::cout);
    if (report.validation_errors > 0) {
      throw std::runtime_error("Vulkan validation reported errors in the viewer:\n" + report.validation_messages);
    }
  });
}

}  // namespace

void add_viewer_commands(CLI::App& app, const std::string& device) {
  add_render_command(app, device);
  add_view_command(app, device);
}

}  // namespace sb::viewer
