// Signal handlers for the commands that run until told to stop (capture, live): the handler
// only sets an atomic that the command polls.
#pragma once

#include <signal.h>

namespace sb::app {

// `once`: the handler is reset after its first signal, so a second Ctrl-C kills as usual.
inline void on_signal(int signal, void (*handler)(int), bool once) {
  struct sigaction sa {};
  sa.sa_handler = handler;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = once ? SA_RESETHAND : 0;
  sigaction(signal, &sa, nullptr);
}

}  // namespace sb::app
