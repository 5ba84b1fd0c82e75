// `stickbend bench`: the frame pipeline timed stage by stage on each backend, with peers
// (Open3D ICP, OpenCV DIS flow, the GPU FEM against the CPU reference) on the same data.
// The measuring is in benchmarks/ (stickbend_bench); this is its command line and printout.
// benchmarks/README.md documents the printout and the JSON.
#pragma once

#include <CLI/CLI.hpp>

#include <string>

namespace sb::app {

void add_bench_command(CLI::App& app, const std::string& device);

}  // namespace sb::app
