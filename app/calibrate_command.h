#pragma once

#include <CLI/CLI.hpp>

namespace sb::app {
// `stickbend calibrate`: stereo calibration from chessboard image pairs.
void add_calibrate_command(CLI::App& app);
}  // namespace sb::app
