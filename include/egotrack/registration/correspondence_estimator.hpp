#pragma once
/// @file correspondence_estimator.hpp
/// What the estimators that fit a warp on point correspondences share (two-pass, three-best,
/// RANSAC): the correspondence finder and the regions it leaves out, the checks before a fit
/// and the bookkeeping after it, so such an estimator writes only its fit.

#include <memory>
#include <optional>
#include <span>

#include <opencv2/core.hpp>

#include "egotrack/core/types.hpp"
#include "egotrack/registration/config.hpp"
#include "egotrack/registration/estimator.hpp"
#include "egotrack/registration/features.hpp"

namespace egotrack {

class DescriptorCandidate;

/// The plausibility thresholds a fit must pass to be ok, resolved for one warp model from
/// ego.features.min_inliers / min_inlier_share (src/registration/fit_checks.hpp applies them).
struct FitChecks {
  int minimal = 1;                ///< Points in the model's minimal sample.
  int min_inliers = 2;            ///< At least minimal + 1.
  double min_inlier_share = 0.0;  ///< Inliers / correspondences at least this.
};

/// An ego-motion estimator that finds correspondences (CorrespondenceFinder) and fits a warp
/// on them; the fit is the only part a derived estimator provides.
class CorrespondenceEstimator : public EgoMotionEstimator {
 public:
  /// Correspondences of the pair, then fit() on them. Frames that are empty or differ in size,
  /// and fewer correspondences than the estimator needs, give ok = false with the reason
  /// (warp: the identity of the estimator's model). Sets `features` and `estimator`. Built
  /// from an EstimatorConfig, a fit that moves the view must also pass ego.verify's
  /// photometric check, and on KLT with ego.verify.fallback a refused pair is tried with
  /// ORB matching + RANSAC before it is written ok = false.
  [[nodiscard]] EgoMotion estimate(const Frame& prev, const Frame& cur) final;
  /// The finder takes no correspondences there (CorrespondenceFinder::set_excluded_regions).
  void set_excluded_regions(std::span<const cv::Rect2d> regions_prev) final;
  /// The correspondences of the last estimate (for diagnostics and drawing).
  [[nodiscard]] const Correspondences& last_correspondences() const { return *last_; }

 protected:
  /// For an estimator that fits config.model on config.features: validates `config` (ConfigError)
  /// and tries no fit on fewer than max(features.min_correspondences, min_correspondences(model))
  /// correspondences.
  explicit CorrespondenceEstimator(const EstimatorConfig& config);
  /// `model` is the model of the identity warp a failure reports; below `min_correspondences`
  /// correspondences the fit is not tried (0: the fit decides). Throws ConfigError for a bad
  /// feature config.
  CorrespondenceEstimator(const FeatureConfig& features, WarpModelKind model, int min_correspondences);
  ~CorrespondenceEstimator() override;

  /// The warp of one pair from its correspondences (at least min_correspondences of them);
  /// `frame` is the frames' size. `features` and `estimator` are filled in by estimate().
  [[nodiscard]] virtual EgoMotion fit(const Correspondences& correspondences, cv::Size frame) = 0;

 private:
  CorrespondenceFinder finder_;
  WarpModelKind model_;
  int min_correspondences_;
  FitChecks checks_;
  Correspondences empty_;
  const Correspondences* last_ = &empty_;
  std::optional<VerifyConfig> verify_;            // the photometric check (EstimatorConfig only)
  std::unique_ptr<DescriptorCandidate> fallback_;  // ORB + RANSAC on refused pairs
};

}  // namespace egotrack
