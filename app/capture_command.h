#pragma once

#include <CLI/CLI.hpp>

namespace sb::app {
// `stickbend cameras`: the GenICam cameras Aravis sees.
void add_cameras_command(CLI::App& app);
// `stickbend capture`: a shot from two cameras.
void add_capture_command(CLI::App& app);
// `stickbend capture-bench`: sustained rate of the fake cameras and of the shot writer.
void add_capture_bench_command(CLI::App& app);
}  // namespace sb::app
