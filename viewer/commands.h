// `stickbend render` (off-screen to PNG/MP4) and `stickbend view` (the window).
#pragma once

#include <CLI/CLI.hpp>

#include <string>

namespace sb::viewer {
// `device` is the program's --device option, read when a command runs.
void add_viewer_commands(CLI::App& app, const std::string& device);
}  // namespace sb::viewer
