// Runs the stickbend program (STICKBEND_EXE, set by the test's cmake file) or another command
// from a test and collects what it printed.
#pragma once

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cstdio>
#include <string>

namespace sb::testing {

struct CommandRun {
  int exit_code = -1;
  std::string output;  // stdout and stderr
};

// Runs `command` in the shell with stdin empty, collecting stdout and stderr.
inline CommandRun run_command(const std::string& command) {
  CommandRun r;
  FILE* pipe = ::popen((command + " 2>&1 </dev/null").c_str(), "r");
  if (!pipe) return r;
  std::array<char, 4096> buffer{};
  while (std::fgets(buffer.data(), buffer.size(), pipe)) r.output += buffer.data();
  const int status = ::pclose(pipe);
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

// `prefix` goes before the program (e.g. "timeout 120 "); stdin is empty.
inline CommandRun run_stickbend(const std::string& args, const std::string& prefix = "") {
  return run_command(prefix + std::string(STICKBEND_EXE) + " " + args);
}

// The program running beside the test (live), read line by line from its stdout and stderr;
// killed at the end of the scope if it still runs.
class RunningStickbend {
 public:
  explicit RunningStickbend(const std::string& args) {
    int fds[2];
    if (::pipe(fds) != 0) return;
    const std::string command = "exec " + std::string(STICKBEND_EXE) + " " + args + " 2>&1 </dev/null";
    pid_ = ::fork();
    if (pid_ == 0) {
      ::dup2(fds[1], 1);
      ::close(fds[0]);
      ::close(fds[1]);
      ::execl("/bin/sh", "sh", "-c", command.c_str(), static_cast<char*>(nullptr));
      ::_exit(127);
    }
    ::close(fds[1]);
    out_ = ::fdopen(fds[0], "r");
  }
  ~RunningStickbend() {
    if (pid_ > 0 && exit_code_ == kRunning) {
      ::kill(pid_, SIGKILL);
      wait();
    }
    if (out_) std::fclose(out_);
  }
  RunningStickbend(const RunningStickbend&) = delete;
  RunningStickbend& operator=(const RunningStickbend&) = delete;

  bool started() const { return pid_ > 0 && out_ != nullptr; }
  // The next line without its newline; false once the program closed its output.
  bool next_line(std::string& line) {
    std::array<char, 16384> buffer{};
    if (!out_ || !std::fgets(buffer.data(), buffer.size(), out_)) return false;
    line = buffer.data();
    if (!line.empty() && line.back() == '\n') line.pop_back();
    output_ += line + "\n";
    return true;
  }
  void send(int signal) const { ::kill(pid_, signal); }
  // The exit status (-1: killed by a signal).
  int wait() {
    if (exit_code_ != kRunning) return exit_code_;
    int status = 0;
    ::waitpid(pid_, &status, 0);
    exit_code_ = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    return exit_code_;
  }
  const std::string& output() const { return output_; }  // the lines read so far

 private:
  static constexpr int kRunning = -1000;
  pid_t pid_ = -1;
  FILE* out_ = nullptr;
  int exit_code_ = kRunning;
  std::string output_;
};

}  // namespace sb::testing
