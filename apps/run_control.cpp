#include "run_control.hpp"

#include <unistd.h>

#include <atomic>
#include <csignal>
#include <cstring>

namespace egotrack::cli {
namespace {

// Only lock-free atomics may be touched from a signal handler.
std::atomic<int> stop_signal{0};
// While SignalsHeld is alive a second signal is deferred instead of ending the process.
std::atomic<bool> held{false};
std::atomic<int> deferred{0};
static_assert(std::atomic<int>::is_always_lock_free);

void write_stderr(const char* text) {
  // write(2) is async-signal-safe; stdio is not. Nothing to do if it fails.
  const auto ignored = ::write(STDERR_FILENO, text, std::strlen(text));
  static_cast<void>(ignored);
}

void set_handler(int sig, void (*handler)(int)) {
  struct sigaction action {};
  action.sa_handler = handler;
  sigemptyset(&action.sa_mask);
  // Restart interrupted system calls: the run is meant to go on to the end of the frame, so a
  // read or write in the middle of it should not fail with EINTR.
  action.sa_flags = SA_RESTART;
  ::sigaction(sig, &action, nullptr);
}

extern "C" void on_stop_signal(int sig) {
  int expected = 0;
  if (stop_signal.compare_exchange_strong(expected, sig)) {
    write_stderr("\negotrack: stopping after the current frame (signal again to quit at once)\n");
    return;
  }
  // Second signal: hard exit with the signal's default action (so the exit status says so),
  // unless the outputs are being completed right now (SignalsHeld): then just after that.
  if (held.load()) {
    deferred.store(sig);
    return;
  }
  set_handler(sig, SIG_DFL);
  ::raise(sig);
}

}  // namespace

void StopRequest::install() {
  set_handler(SIGINT, on_stop_signal);
  set_handler(SIGTERM, on_stop_signal);
}

bool StopRequest::requested() { return stop_signal.load(std::memory_order_relaxed) != 0; }

int StopRequest::signal_number() { return stop_signal.load(std::memory_order_relaxed); }

void StopRequest::reset() {
  stop_signal.store(0);
  install();
}

RunInterrupted interrupted_error() {
  const int sig = StopRequest::signal_number();
  const char* name = sig == SIGINT ? "SIGINT" : sig == SIGTERM ? "SIGTERM" : "a signal";
  return RunInterrupted(sig, std::string("interrupted by ") + name +
                                 ": partial outputs kept under their .part names, earlier outputs untouched");
}

SignalsHeld::SignalsHeld() { held.store(true); }

SignalsHeld::~SignalsHeld() {
  held.store(false);
  // A second signal that came while held ends the process now, as it would have.
  const int sig = deferred.exchange(0);
  if (sig != 0) {
    set_handler(sig, SIG_DFL);
    ::raise(sig);
  }
}

}  // namespace egotrack::cli
