#pragma once
/// @file ransac.hpp
/// The RANSAC baseline: OpenCV's robust fits on the same correspondences the other
/// estimators see.

#include <string_view>
#include <vector>

#include "egotrack/registration/config.hpp"
#include "egotrack/registration/correspondence_estimator.hpp"
#include "egotrack/registration/features.hpp"
#include "egotrack/core/types.hpp"

namespace egotrack {

/// Reusable buffers of fit_ransac.
struct RansacScratch {
  cv::Mat inlier_mask;
  std::vector<std::uint8_t> use;
};

/// RANSAC fit of `model` on given correspondences: cv::estimateAffine2D (affine),
/// cv::estimateAffinePartial2D (similarity), cv::findHomography RANSAC (homography); for
/// bilinear and pseudo-perspective the inliers of a RANSAC homography, then the closed-form
/// least-squares fit of the model on them. ok = false with a message when there are too
/// few correspondences or RANSAC finds no model. `frame` sizes the H_cur_prev of bilinear
/// and pseudo-perspective warps; `scratch` holds the buffers, reused from call to call.
/// features/estimator are left for the caller.
[[nodiscard]] EgoMotion fit_ransac(const Correspondences& corr, WarpModelKind model, const RansacConfig& config,
                                   cv::Size frame, RansacScratch& scratch);
/// The same, with buffers of its own.
[[nodiscard]] EgoMotion fit_ransac(const Correspondences& corr, WarpModelKind model, const RansacConfig& config,
                                   cv::Size frame);

/// RANSAC on KLT (default), ORB or SIFT correspondences.
class RansacEstimator : public CorrespondenceEstimator {
 public:
  /// Throws ConfigError for a bad config.
  explicit RansacEstimator(const EstimatorConfig& config) : CorrespondenceEstimator(config), config_(config) {}
  [[nodiscard]] std::string_view name() const override { return "ransac"; }

 private:
  [[nodiscard]] EgoMotion fit(const Correspondences& correspondences, cv::Size frame) override {
    return fit_ransac(correspondences, config_.model, config_.ransac, frame, scratch_);
  }
  EstimatorConfig config_;
  RansacScratch scratch_;
};

}  // namespace egotrack
