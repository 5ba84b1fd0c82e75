#pragma once

#include <CLI/CLI.hpp>

#include <string>

#include "pipeline/process_shot.h"

namespace sb::app {
// `stickbend process`: the per-frame pipeline over a shot into a result directory.
// `device`: the global --device option (read when the command runs).
void add_process_command(CLI::App& app, const std::string& device);
// The summary lines process and demo print.
void print_process_summary(const ProcessSummary& summary, const std::string& out);
}  // namespace sb::app
