#pragma once

#include <CLI/CLI.hpp>

#include <filesystem>
#include <string>
#include <vector>

#include "analysis/shot_summary.h"

namespace sb::app {

// `stickbend summary DIR...`: one table over result directories.
void add_summary_command(CLI::App& app);

// Prints the table and, where `out` is given, writes summary.csv, summary.json and summary.png
// into it. `batch` ends with this too.
void report_summary(const std::vector<ShotSummary>& shots, const std::filesystem::path& out,
                    const std::string& group_by);

}  // namespace sb::app
