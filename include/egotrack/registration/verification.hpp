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
  const cv::Mat* prev = nullptr;              ///< Grey frames of the pair: the photometric check
  const cv::Mat* cur = nullptr;               ///< and the shared view need both (else skipped).
};

/// What a warp leaves of a pair, on a grid of prev's pixels (about 2000 of them) that the warp
/// maps inside cur: the median absolute grey difference after the warp and without motion (the
/// median, so movers covering less than half the view do not decide it), and the share of the
/// grid inside (the shared view).
struct PhotometricResidual {
  double warped = 0.0;  ///< median |cur(W x) - prev(x)|, grey levels (quarter-level bins).
  double still = 0.0;   ///< median |cur(x) - prev(x)| on the same pixels.
  double shared = 0.0;  ///< Share of prev's grid that W maps into cur, in [0, 1].
};

/// The residuals of `warp` between the grey frames `prev` and `cur` (same size, CV_8UC1).
[[nodiscard]] PhotometricResidual photometric_residual(const Warp& warp, const cv::Mat& prev, const cv::Mat& cur);

/// Why the photometric check refuses `warp` with residuals `r` over a frame of `frame` size, or
/// nullopt (also when the check is off or the warp moves the view less than
/// residual_min_motion).
[[nodiscard]] std::optional<std::string> photometric_failure(const Warp& warp, const PhotometricResidual& r,
                                                             cv::Size frame, const VerifyConfig& config);

/// Why `candidate` cannot be believed (a message naming the failed check and its numbers), or
/// nullopt when it passes every check `config` sets: motion ok; inliers >= min_inliers and
/// inliers / correspondences >= min_inlier_share; for KLT, correspondences / corners >=
/// min_tracked_share; with a coarse warp, mean grid distance to it <= max_disagreement over
/// a frame of `frame` size. With the frames: the shares count only what the warp keeps in
/// view (corners times the shared view, correspondences whose prev point it maps into cur:
/// nothing outside can be tracked or matched), descriptor matches have no share check (their
/// share is the matcher's outlier rate, not the warp's), and a warp moving the view by at
/// least residual_min_motion must pass the photometric check (max_residual_ratio).
[[nodiscard]] std::optional<std::string> check_motion(const MotionCandidate& candidate, cv::Size frame,
                                                      const VerifyConfig& config);

}  // namespace egotrack
