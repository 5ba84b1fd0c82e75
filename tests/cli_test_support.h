// Runs the stickbend program from a test (STICKBEND_EXE, set by the test's cmake file) and
// collects what it printed.
#pragma once

#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <string>

namespace sb::testing {

struct CommandRun {
  int exit_code = -1;
  std::string output;  // stdout and stderr
};

// `prefix` goes before the program (e.g. "timeout 120 "); stdin is empty.
inline CommandRun run_stickbend(const std::string& args, const std::string& prefix = "") {
  CommandRun r;
  const std::string command = prefix + std::string(STICKBEND_EXE) + " " + args + " 2>&1 </dev/null";
  FILE* pipe = ::popen(command.c_str(), "r");
  if (!pipe) return r;
  std::array<char, 4096> buffer{};
  while (std::fgets(buffer.data(), buffer.size(), pipe)) r.output += buffer.data();
  const int status = ::pclose(pipe);
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

}  // namespace sb::testing
