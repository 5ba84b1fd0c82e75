// Signal handlers for the commands that run until told to stop (capture, live): the handler
// only sets an atomic that the command polls.
#pragma once

#include <signal.h>

#include <initializer_list>
#include <vector>

namespace sb::app {

// `once`: the handler is reset after its first signal, so a second Ctrl-C kills as usual.
inline void on_signal(int signal, void (*handler)(int), bool once) {
  struct sigaction sa {};
  sa.sa_handler = handler;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = once ? SA_RESETHAND : 0;
  sigaction(signal, &sa, nullptr);
}

// The handlers of a command's run, installed for its scope, each signal back to its default at
// the end.
struct SignalHandler {
  int signal;
  void (*handler)(int);
  bool once;
};
class ScopedSignalHandlers {
 public:
  explicit ScopedSignalHandlers(std::initializer_list<SignalHandler> handlers) : handlers_(handlers) {
    for (const SignalHandler& h : handlers_) on_signal(h.signal, h.handler, h.once);
  }
  ~ScopedSignalHandlers() {
    for (const SignalHandler& h : handlers_) ::signal(h.signal, SIG_DFL);
  }
  ScopedSignalHandlers(const ScopedSignalHandlers&) = delete;
  ScopedSignalHandlers& operator=(const ScopedSignalHandlers&) = delete;

 private:
  std::vector<SignalHandler> handlers_;
};

}  // namespace sb::app
