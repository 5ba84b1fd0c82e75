#pragma once

#include <CLI/CLI.hpp>

#include <map>
#include <string>

namespace sb::app {

// --label KEY=VALUE, repeatable: what the shot is of ("player", "stick", ...), kept in
// shot.json's "labels" for `summary` and `batch`.
void add_label_option(CLI::App* cmd, std::map<std::string, std::string>& labels);

}  // namespace sb::app
