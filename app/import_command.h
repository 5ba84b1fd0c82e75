#pragma once

#include <CLI/CLI.hpp>

namespace sb::app {
// `stickbend import`: two videos or two image sequences into a shot directory.
void add_import_command(CLI::App& app);
}  // namespace sb::app
