#pragma once
/// @file ransac_estimator.hpp
/// The RANSAC baseline: OpenCV's robust fits on the same correspondences the other
/// estimators see.

#include <string_view>
#include <vector>

#include "egotrack/registration/config.hpp"
#include "egotrack/registration/estimator.hpp"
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
/// and pseudo-perspective warps. features/estimator are left for the caller.
[[nodiscard]] EgoMotion fit_ransac(const Correspondences& corr, WarpModelKind model, const RansacConfig& config,
                                   cv::Size frame);
/// The same, with caller-owned buffers.
[[nodiscard]] EgoMotion fit_ransac(const Correspondences& corr, WarpModelKind model, const RansacConfig& config,
                                   cv::Size frame, RansacScratch& scratch);

/// RANSAC on KLT (default), ORB or SIFT correspondences.
class RansacEstimator : public EgoMotionEstimator {
 public:
  /// Throws ConfigError for a bad config.
  explicit RansacEstimator(const EstimatorConfig& config);
  [[nodiscard]] EgoMotion estimate(const Frame& prev, const Frame& cur) override;
  [[nodiscard]] std::string_view name() const override { return "ransac"; }
  void set_excluded_regions(std::span<const cv::Rect2d> regions_prev) override {
    finder_.set_excluded_regions(regions_prev);
  }

 private:
  EstimatorConfig config_;
  CorrespondenceFinder finder_;
  RansacScratch scratch_;
};

}  // namespace egotrack
