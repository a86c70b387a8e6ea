#pragma once
/// @file estimator.hpp
/// The run-time choice of ego-motion estimator. Each estimator has its own header (two_pass.hpp,
/// three_best.hpp, ransac.hpp, fourier_mellin.hpp, epipolar.hpp; the first three share
/// correspondence_estimator.hpp); this header holds the interface they share and the factory.

#include <memory>
#include <optional>
#include <span>
#include <string_view>

#include <opencv2/core.hpp>

#include "egotrack/registration/config.hpp"
#include "egotrack/core/camera.hpp"
#include "egotrack/core/types.hpp"

namespace egotrack {

/// Estimates the warp that maps pixels of `prev` onto `cur`.
///
/// Precondition: both frames have grey images of the same size. Estimators may keep state
/// between calls (e.g. the features of the last frame) but must give the same result for
/// the same pair whatever came before.
class EgoMotionEstimator {
 public:
  virtual ~EgoMotionEstimator() = default;
  /// Never throws for expected failures (blank frame, too few features): returns an
  /// EgoMotion with ok = false and a message instead.
  [[nodiscard]] virtual EgoMotion estimate(const Frame& prev, const Frame& cur) = 0;
  /// Regions of the next call's `prev` that move on their own (e.g. the boxes of confirmed
  /// tracks, as the Tracker passes them): feature-based estimators take no correspondences
  /// there, so a large moving object cannot pull the warp onto itself. They hold until
  /// replaced; an empty span clears them. The default ignores them (estimators without
  /// features, such as Fourier-Mellin).
  virtual void set_excluded_regions(std::span<const cv::Rect2d> regions_prev) { (void)regions_prev; }
  /// The camera's motion from the next call's `prev` to its `cur`, from a live IMU (a log goes
  /// to the estimator's constructor instead). Holds for the next estimate() only; nullopt
  /// clears it. The default ignores it (estimators without an epipolar model).
  virtual void set_motion_prior(const std::optional<MotionPrior>& prior) { (void)prior; }
  /// The command-line name ("two-pass", "three-best", "ransac", ...).
  [[nodiscard]] virtual std::string_view name() const = 0;
};

/// Builds the estimator that `config.kind` names. Throws ConfigError for a bad config.
[[nodiscard]] std::unique_ptr<EgoMotionEstimator> make_estimator(const EstimatorConfig& config);

}  // namespace egotrack
