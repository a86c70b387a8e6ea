#pragma once
/// @file progress.hpp
/// The progress line and log set-up of the egotrack program.
///
/// On a terminal, a run shows one line on stderr, redrawn in place with '\r':
///
///     track  120/500  24.3 frames/s  ETA 00:15
///
/// Log messages (spdlog, also on stderr) erase the line, print, and let it be redrawn, so the
/// two never mix. When stderr is a file or pipe, or with --quiet, no line is drawn at all.

#include <chrono>
#include <cstdio>
#include <string>
#include <string_view>

namespace egotrack::cli {

/// Whether stderr (fd 2) is a terminal.
[[nodiscard]] bool stderr_is_terminal();

/// Sets up spdlog's default logger on stderr: level warn with `quiet`, else info (one-line
/// results) for verbosity 0, debug for 1, trace for 2 or more. Safe to call more than once.
void setup_logging(int verbosity, bool quiet);

/// A '\r' progress line on stderr for a loop over `total` items.
///
/// Invariants: draws only when enabled (requested and stderr a terminal); redraws at most 10
/// times a second, plus the first and the last update; at most one Progress draws at a time
/// (a second one stays silent). Not thread-safe: update() from one thread.
class Progress {
 public:
  /// `total` <= 0 means unknown (no ETA is shown). `enabled` is the caller's wish (false with
  /// --quiet); the line is drawn only when stderr is also a terminal.
  Progress(std::string label, int total, bool enabled);
  /// As above, drawing on `out` instead of stderr when `out` is a terminal (for tests).
  Progress(std::string label, int total, bool enabled, std::FILE* out);
  ~Progress();  ///< Calls finish().
  Progress(const Progress&) = delete;
  Progress& operator=(const Progress&) = delete;

  /// `done` items are complete. Cheap when nothing is drawn (one clock read).
  void update(int done);
  /// As update(done), with `note` after the rate (a live input's "dropped 3  latency 41 ms").
  void update(int done, std::string_view note);
  /// Draws the final state and ends the line with '\n' (when anything was drawn). Idempotent.
  void finish();

  /// Whether this progress line draws at all.
  [[nodiscard]] bool enabled() const { return enabled_; }

  /// The text of the line (no '\r'): "label  done/total  xx.x frames/s  ETA mm:ss", or
  /// "label  done  xx.x frames/s" when total <= 0; "--" stands for a rate or ETA not yet known.
  [[nodiscard]] static std::string format_line(std::string_view label, int done, int total, double elapsed_seconds);

 private:
  friend class ProgressSink;
  using Clock = std::chrono::steady_clock;
  void draw_locked();   // writes the line; caller holds the draw mutex
  void erase_locked();  // blanks the line (before a log message)

  std::string label_;
  int total_ = 0;
  bool enabled_ = false;
  bool finished_ = false;
  int done_ = 0;
  std::FILE* out_ = nullptr;
  Clock::time_point start_;
  Clock::time_point last_draw_;
  bool drawn_ = false;
  std::size_t width_ = 0;  // length of the line on screen, to blank leftovers
  std::string buffer_;     // reused for every draw
  std::string note_;       // shown after the rate
};

}  // namespace egotrack::cli
