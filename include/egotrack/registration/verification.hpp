#pragma once
/// @file verification.hpp
/// Checks a registration passes before it is believed: a warp fitted on correspondences that
/// mostly failed to track, or on a small share of them, or far from the coarse estimate it
/// started from, is more often wrong than right (docs/registration.md, "Big steps"). The
/// hybrid estimator tries its next candidate when one fails; other estimators may use it too.

#include <optional>
#include <string>

#include <opencv2/core.hpp>

#include "egotrack/core/types.hpp"
#include "egotrack/registration/config.hpp"
#include "egotrack/registration/features.hpp"

namespace egotrack {

/// What a check knows about one registration.
struct MotionCandidate {
  const EgoMotion* motion = nullptr;          ///< The fit (must be set).
  const Correspondences* correspondences = nullptr;  ///< What it was fitted on (must be set).
  bool tracked = false;                       ///< KLT tracks (the tracked-share check applies).
  const Warp* coarse = nullptr;               ///< The coarse warp it started from, if any.
};

/// Why `candidate` cannot be believed (a message naming the failed check and its numbers), or
/// nullopt when it passes every check `config` sets: motion ok; inliers >= min_inliers and
/// inliers / correspondences >= min_inlier_share; for KLT, correspondences / corners >=
/// min_tracked_share; with a coarse warp, mean grid distance to it <= max_disagreement over
/// a frame of `frame` size.
[[nodiscard]] std::optional<std::string> check_motion(const MotionCandidate& candidate, cv::Size frame,
                                                      const VerifyConfig& config);

}  // namespace egotrack
