#pragma once
/// @file evaluation/benchmark.hpp
/// The timing behind `egotrack bench`: the whole pipeline per stage over frames held in
/// memory, and Jung & Sukhatme's two-pass fit against OpenCV's RANSAC on the same
/// correspondences in the same run.

#include <vector>

#include "egotrack/core/types.hpp"
#include "egotrack/tracker.hpp"

namespace egotrack {

/// Mean time per frame of each stage and of the whole Tracker::process call.
struct PipelineTiming {
  StageTimes mean;             ///< Milliseconds per frame, per stage.
  double end_to_end_ms = 0.0;  ///< Wall time of Tracker::process, per frame.
  int frames_timed = 0;
  double mean_particles = 0.0;
};

/// Runs a Tracker over `frames` `repeat` times (the first pass warms caches and buffers and is
/// not counted; the tracker is reset before each pass). Precondition: repeat >= 2.
[[nodiscard]] PipelineTiming time_pipeline(const std::vector<Frame>& frames, const TrackerConfig& config, int repeat);

/// The two-pass and the RANSAC fit on the same correspondences of each frame pair.
struct FitComparison {
  std::vector<double> two_pass_ms, ransac_ms;  ///< Every timing, milliseconds.
  /// Mean grid error against the truth, px, per pair whose fit was ok (empty without truth).
  std::vector<double> two_pass_error, ransac_error;
};

/// Times both fits `repeat` times per consecutive pair, each with its reused scratch (as in a
/// stream) and the order alternating, so neither always gets the warmer cache. `truth[i]`, when
/// given, is the true warp from frames[i] to frames[i + 1].
[[nodiscard]] FitComparison compare_fits(const std::vector<Frame>& frames, const EstimatorConfig& config, int repeat,
                                         const std::vector<Warp>& truth = {});

}  // namespace egotrack
