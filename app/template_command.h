// `stickbend template` (build a template bundle) and `stickbend check-template` (check one).
#pragma once

#include <CLI/CLI.hpp>

namespace sb {

// Registers both subcommands on `app`. Their callbacks print progress and counts to stdout and
// throw std::runtime_error subclasses (sb::TemplateError, sb::FileError) on failure; the caller
// prints what() and exits non-zero. A failed run leaves no output directory behind.
void add_template_command(CLI::App& app);

}  // namespace sb
