#include "geometry/subprocess.h"

#include <cerrno>
#include <cstring>

#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

extern char** environ;

namespace sb {

std::string ProgramRun::describe() const {
  if (!error.empty()) return error;
  if (signal != 0) return "signal " + std::to_string(signal);
  return "exit status " + std::to_string(exit_code);
}

ProgramRun run_program(const std::vector<std::string>& argv, const std::filesystem::path& log) {
  ProgramRun run;
  if (argv.empty()) {
    run.error = "no program to run";
    return run;
  }
  std::vector<std::string> args = argv;
  std::vector<char*> pointers;
  for (std::string& a : args) pointers.push_back(a.data());
  pointers.push_back(nullptr);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  if (!log.empty()) {
    posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    posix_spawn_file_actions_adddup2(&actions, STDOUT_FILENO, STDERR_FILENO);
  }
  pid_t pid = 0;
  const int err = posix_spawnp(&pid, args[0].c_str(), &actions, nullptr, pointers.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  if (err != 0) {
    run.error = "cannot run " + args[0] + ": " + std::strerror(err);
    return run;
  }
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0)
    if (errno != EINTR) {
      run.error = "waiting for " + args[0] + " failed: " + std::strerror(errno);
      return run;
    }
  if (WIFSIGNALED(status)) run.signal = WTERMSIG(status);
  else run.exit_code = WEXITSTATUS(status);
  return run;
}

}  // namespace sb
