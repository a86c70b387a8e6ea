#pragma once
/// @file three_best.hpp
/// The ego-motion report's three-best-match affine (its 3.1.4, proposed there as a one-step
/// alternative to Jung & Sukhatme's two passes): the three best-ranked descriptor matches that
/// span a large enough triangle determine the six affine parameters exactly.

#include <array>
#include <optional>
#include <string_view>

#include "egotrack/registration/config.hpp"
#include "egotrack/registration/correspondence_estimator.hpp"
#include "egotrack/registration/features.hpp"
#include "egotrack/core/types.hpp"

namespace egotrack {

/// The affine warp that maps prev[k] exactly onto cur[k], k = 0..2 (the 6x6 system of Eq. 1
/// solved with Eigen). nullopt when either triangle's area is below `min_area_px` (square
/// pixels; near-collinear points make the system ill-conditioned) or the solve fails.
[[nodiscard]] std::optional<Warp> affine_from_three(const std::array<cv::Point2f, 3>& prev,
                                                    const std::array<cv::Point2f, 3>& cur, double min_area_px);

/// The affine from the best well-spread triple of ranked matches.
///
/// Scans the first `config.candidates` matches (best first) for triples in the order of
/// their worst rank (then the next-worst, then the best) whose triangles in prev and cur both
/// have an area of at least min_triangle_area * frame area; of the first `config.triples`
/// such triples the one with the most matches within `agree_px` of its affine wins (the
/// earlier on a tie; triples = 1 is the seed's first triple). ok = false when no triple
/// qualifies. With config.refine the warp is then refitted in `model` (least squares on the
/// matches that agree), kept only when no fewer agree; without it the result is the triple's
/// affine. inliers, rms and confidence are the count, residual RMS and share of all matches
/// within `agree_px` of the fit.
[[nodiscard]] EgoMotion fit_three_best(const Correspondences& ranked, const ThreeBestConfig& config, cv::Size frame,
                                       double agree_px = 2.0, WarpModelKind model = WarpModelKind::Affine);

/// Three-best estimator on ORB (default; FeatureKind::Klt is read as ORB, because KLT tracks
/// have no similarity rank) or SIFT matches. The triple gives an affine; the refit is in
/// ego.model (which must be affine without ego.three_best.refine).
class ThreeBestEstimator : public CorrespondenceEstimator {
 public:
  /// Throws ConfigError for a bad config.
  explicit ThreeBestEstimator(const EstimatorConfig& config);
  [[nodiscard]] std::string_view name() const override { return "three-best"; }

 private:
  [[nodiscard]] EgoMotion fit(const Correspondences& ranked, cv::Size frame) override {
    return fit_three_best(ranked, config_.three_best, frame, 2.0, config_.model);
  }
  static FeatureConfig descriptor_features(FeatureConfig f);
  EstimatorConfig config_;
};

}  // namespace egotrack
