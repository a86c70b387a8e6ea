#pragma once
/// @file run_control.hpp
/// Graceful interruption of a run by SIGINT (Ctrl-C) or SIGTERM.
///
/// The first signal only sets a flag: the run loop checks StopRequest::requested() between
/// frames, finishes the current frame, closes the video and writes its summary. A second
/// signal restores the default action and re-raises it, so the process ends at once.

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

}  // namespace egotrack::cli
