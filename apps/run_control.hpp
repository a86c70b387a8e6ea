#pragma once
/// @file run_control.hpp
/// Graceful interruption of a run by SIGINT (Ctrl-C) or SIGTERM.
///
/// The first signal only sets a flag: the run loop checks StopRequest::requested() between
/// frames, finishes the current frame, closes the video and writes its summary. A second
/// signal restores the default action and re-raises it, so the process ends at once.

#include <stdexcept>
#include <string>

namespace egotrack::cli {

/// Process-wide stop flag set from SIGINT / SIGTERM handlers (async-signal-safe: the handler
/// only stores to a lock-free atomic, calls write(2), sigaction(2) and raise(3)).
class StopRequest {
 public:
  /// Installs the handlers for SIGINT and SIGTERM (idempotent). Call once, before the run.
  static void install();
  /// Whether a stop was asked for since install() (or reset()).
  [[nodiscard]] static bool requested();
  /// The signal that asked for the stop (SIGINT, SIGTERM), or 0.
  [[nodiscard]] static int signal_number();
  /// Clears the flag and re-arms the handlers (a following signal is again the "first").
  static void reset();
};

/// Thrown when a run stopped on request; main() exits with 128 + the signal (130 for SIGINT,
/// 143 for SIGTERM), as a shell reports a process killed by it.
struct RunInterrupted : std::runtime_error {
  explicit RunInterrupted(int signal, const std::string& message) : std::runtime_error(message), signal(signal) {}
  int signal;
  [[nodiscard]] int exit_code() const { return 128 + signal; }
};

/// The error that ends a run stopped by StopRequest: names the signal and says that partial
/// outputs were kept under their part names and no earlier output was replaced.
[[nodiscard]] RunInterrupted interrupted_error();

/// While alive (the renames that complete a run's outputs) a second signal does not end the
/// process at once but when the scope ends, so a signal cannot leave some outputs renamed and
/// others not.
class SignalsHeld {
 public:
  SignalsHeld();
  ~SignalsHeld();
  SignalsHeld(const SignalsHeld&) = delete;
  SignalsHeld& operator=(const SignalsHeld&) = delete;
};

}  // namespace egotrack::cli
