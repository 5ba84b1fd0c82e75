// Running another program (tetgen, GNU parallel) and waiting for it.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

namespace sb {

struct ProgramRun {
  std::string error;   // why it could not be started or waited for; empty when it ran
  int exit_code = -1;  // its exit status, when it exited
  int signal = 0;      // the signal that ended it, when one did
  bool succeeded() const { return error.empty() && signal == 0 && exit_code == 0; }
  // "exit status 3", "signal 6", or the error.
  std::string describe() const;
};

// Runs argv[0], searched on PATH, and waits for it. Its stdout and stderr go to `log` when one
// is given (created or truncated), else to this program's.
ProgramRun run_program(const std::vector<std::string>& argv, const std::filesystem::path& log = {});

}  // namespace sb
