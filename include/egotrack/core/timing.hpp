#pragma once
/// @file timing.hpp
/// Wall time in milliseconds, as every per-stage timing reports it (StageTimes, StereoTimes,
/// the report's ReportFrame::ms, the bench command): one clock and one conversion for all.

#include <chrono>

namespace egotrack {

/// The clock of every timing: monotonic, so a duration is never negative.
using Clock = std::chrono::steady_clock;

/// Milliseconds from `start` to `end`.
[[nodiscard]] inline double ms_between(Clock::time_point start, Clock::time_point end) {
  return std::chrono::duration<double, std::milli>(end - start).count();
}

/// Milliseconds from `start` to now.
[[nodiscard]] inline double ms_since(Clock::time_point start) { return ms_between(start, Clock::now()); }

}  // namespace egotrack
