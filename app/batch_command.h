#pragma once

#include <CLI/CLI.hpp>

#include <filesystem>
#include <string>

namespace sb::app {

// `stickbend batch SHOT... --out DIR`: one `process` job a shot through GNU parallel, then the
// summary of them all.
void add_batch_command(CLI::App& app, const std::string& device);

// The result directory's name under --out of the shot at `index` (1 up) of the list:
// "0007-slap". scripts/slurm/process-array.sbatch names its results the same way.
std::string batch_result_name(int index, const std::filesystem::path& shot);

}  // namespace sb::app
