#pragma once

#include <CLI/CLI.hpp>

namespace sb::app {
// `stickbend demo`: the main job on the built-in synthetic shot.
void add_demo_command(CLI::App& app);
}  // namespace sb::app
