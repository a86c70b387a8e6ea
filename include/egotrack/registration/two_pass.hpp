#pragma once
/// @file two_pass.hpp
/// Jung & Sukhatme's two-pass (iterated) least squares (ego-motion report 3.1.3, Eq. 4-5): fit T0
/// on all correspondences, keep those with residual below epsilon, refit on them, and repeat until
/// the inlier set stops changing.

#include <string_view>
#include <vector>

#include "egotrack/registration/config.hpp"
#include "egotrack/registration/correspondence_estimator.hpp"
#include "egotrack/registration/features.hpp"
#include "egotrack/registration/ransac.hpp"
#include "egotrack/core/types.hpp"
#include "egotrack/core/warp.hpp"

namespace egotrack {

/// Reusable buffers of fit_two_pass (so a stream fits without heap churn).
struct TwoPassScratch {
  std::vector<std::uint8_t> use, next;
  std::vector<double> residual, sorted;
  NormalisedCorrespondences points;  ///< The correspondences, normalised once per fit.
  RansacScratch ransac;              ///< The consensus start's RANSAC.
};

/// The iterated least-squares fit of `model` on given correspondences.
///
/// With consensus_threshold > 0 the passes below run twice, from the inliers of a RANSAC fit
/// (fit_ransac) at that threshold (when they are enough for the model) and from all N, and
/// the run keep_consensus_run chooses is returned. The passes: T0 is fitted on the
/// start set; then up to trim_passes concentration steps refit on the share
/// `trim` with the smallest residuals (until that subset repeats); then Jung-Sukhatme's
/// passes: residuals r_i = |cur_i - T(prev_i)| over all N, threshold eps = epsilon, or with
/// robust_epsilon eps = clamp(median(r) + mad_factor * 1.4826 * MAD(r), epsilon_min,
/// epsilon) (median and MAD over all N, robust while outliers are fewer than half),
/// inliers = {r_i < eps}, refit on them; until the inlier set repeats or max_passes fits.
/// Returns ok = false with a message when there are fewer correspondences or inliers than
/// the model needs, or the fit is degenerate. `frame` sizes the H_cur_prev of bilinear and
/// pseudo-perspective warps; `scratch` holds the buffers, reused from call to call.
/// features/estimator are left for the caller.
[[nodiscard]] EgoMotion fit_two_pass(const Correspondences& corr, WarpModelKind model, const TwoPassConfig& config,
                                     cv::Size frame, TwoPassScratch& scratch);
/// The same, with buffers of its own.
[[nodiscard]] EgoMotion fit_two_pass(const Correspondences& corr, WarpModelKind model, const TwoPassConfig& config,
                                     cv::Size frame);

/// Whether fit_two_pass keeps its run from the consensus (`from_consensus`, both runs ok) over
/// the one from all correspondences. At t = 3 x from_consensus.rms clamped to [epsilon_min,
/// epsilon]: the run with more correspondences within t (`from_all` on a tie), unless the run
/// with the lower MSAC cost (sum over `corr` of min(r^2, t^2)) is the other one and the two
/// warps' mean grid distance over `frame` (over the correspondences' extent when empty) is more
/// than config.cost_gate x t; then the lower cost.
[[nodiscard]] bool keep_consensus_run(const EgoMotion& from_consensus, const EgoMotion& from_all,
                                      const Correspondences& corr, const TwoPassConfig& config, cv::Size frame);

/// Two-pass least squares on KLT (default), ORB or SIFT correspondences.
class TwoPassEstimator : public CorrespondenceEstimator {
 public:
  /// Throws ConfigError for a bad config.
  explicit TwoPassEstimator(const EstimatorConfig& config) : CorrespondenceEstimator(config), config_(config) {}
  [[nodiscard]] std::string_view name() const override { return "two-pass"; }

 private:
  [[nodiscard]] EgoMotion fit(const Correspondences& correspondences, cv::Size frame) override {
    return fit_two_pass(correspondences, config_.model, config_.two_pass, frame, scratch_);
  }
  EstimatorConfig config_;
  TwoPassScratch scratch_;
};

}  // namespace egotrack
