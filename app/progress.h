// One-line progress on stderr for long jobs: done/total, rate and time left.
#pragma once

#include <chrono>
#include <string>

namespace sb::app {

class ProgressLine {
 public:
  explicit ProgressLine(std::string what);
  void update(int done, int total);
  void finish();

 private:
  std::string what_;
  std::chrono::steady_clock::time_point start_;
  bool open_ = false;
};

}  // namespace sb::app
