#include "app/progress.h"

#include <cstdio>
#include <unistd.h>

namespace sb::app {

ProgressLine::ProgressLine(std::string what) : what_(std::move(what)), start_(std::chrono::steady_clock::now()) {}

void ProgressLine::update(int done, int total) {
  const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  const double rate = elapsed > 0 ? done / elapsed : 0;
  const double left = rate > 0 ? (total - done) / rate : 0;
  // A terminal gets one rewritten line; a log gets a line every tenth of the job.
  const bool tty = ::isatty(STDERR_FILENO) != 0;
  if (!tty && done != total && total >= 10 && done % (total / 10) != 0) return;
  std::fprintf(stderr, "%s%s: %d/%d  %.2f/s  %.0f s left%s", tty ? "\r" : "", what_.c_str(), done, total,
               rate, left, tty ? "   " : "\n");
  std::fflush(stderr);
  open_ = tty;
}

void ProgressLine::finish() {
  if (open_) std::fputc('\n', stderr);
  open_ = false;
}

}  // namespace sb::app
