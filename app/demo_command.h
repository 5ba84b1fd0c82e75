#pragma once

#include <CLI/CLI.hpp>

#include <string>

namespace sb::app {
// `stickbend demo`: the main job on the built-in synthetic shot.
// `device`: the global --device option.
void add_demo_command(CLI::App& app, const std::string& device);
}  // namespace sb::app
