// `stickbend compare`: the GPU stages against their CPU references on the same frames, each
// pair given the same inputs, and the two whole pipelines end to end; exits non-zero when a
// stage is out of its stated tolerance.
#pragma once

#include <CLI/CLI.hpp>

#include <string>

namespace sb::app {
void add_compare_command(CLI::App& app, const std::string& device);
}  // namespace sb::app
