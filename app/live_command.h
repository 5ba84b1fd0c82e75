// `stickbend live`: the coach's loop in one command (app/live_session.h does the work).
#pragma once

#include <CLI/CLI.hpp>

#include <string>

namespace sb::app {
// `device` is the program's --device option, read when the command runs.
void add_live_command(CLI::App& app, const std::string& device);
}  // namespace sb::app
