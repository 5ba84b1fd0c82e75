#pragma once

#include <CLI/CLI.hpp>

namespace sb::app {
// `stickbend eval`: a reconstruction against the truth of a synthetic shot.
void add_eval_command(CLI::App& app);
}  // namespace sb::app
