#pragma once

#include <CLI/CLI.hpp>

namespace sb::app {
// `stickbend synth`: writes a synthetic shot with ground truth.
void add_synth_command(CLI::App& app);
}  // namespace sb::app
