#pragma once
/// @file hybrid.hpp
/// Coarse-to-fine registration for big steps between frames (`--estimator hybrid`): KLT is the
/// most precise correspondence source but loses its features beyond its pyramid's reach;
/// Fourier-Mellin survives big shifts and rotations but is less precise. Here each KLT track
/// starts where a coarse warp predicts its corner lands, the fine warp is fitted on the result,
/// and every candidate is checked (verification.hpp) before it is believed.

#include <memory>
#include <span>
#include <string_view>

#include "egotrack/core/types.hpp"
#include "egotrack/registration/config.hpp"
#include "egotrack/registration/estimator.hpp"
#include "egotrack/registration/features.hpp"
#include "egotrack/registration/ransac.hpp"
#include "egotrack/registration/two_pass.hpp"

namespace egotrack {

class DescriptorCandidate;

class FourierMellinEstimator;

/// The hybrid estimator. Candidates, in order, until one passes check_motion(config.verify):
///  1. KLT from no motion (what two-pass does: on ordinary footage the result is two-pass's);
///  2. KLT started from the last pair's warp (constant-velocity prediction), when that pair was
///     believed and moved;
///  3. KLT started from the coarse Fourier-Mellin similarity (at hybrid.coarse_width), the fine
///     warp also checked against it (with hybrid.always_coarse this is the only KLT candidate);
///  4. ORB matching with RANSAC (hybrid.descriptor_fallback).
/// The fine fit is hybrid.fine (two-pass or RANSAC) on config.model. When none passes, the
/// result is ok = false with every candidate's reason, so the filter coasts. A candidate that
/// passes is the same whatever came before up to LK's convergence (its start differs).
class HybridEstimator final : public EgoMotionEstimator {
 public:
  /// Throws ConfigError for a bad config.
  explicit HybridEstimator(const EstimatorConfig& config);
  ~HybridEstimator() override;
  HybridEstimator(const HybridEstimator&) = delete;
  HybridEstimator& operator=(const HybridEstimator&) = delete;

  [[nodiscard]] EgoMotion estimate(const Frame& prev, const Frame& cur) override;
  void set_excluded_regions(std::span<const cv::Rect2d> regions_prev) override;
  [[nodiscard]] std::string_view name() const override { return "hybrid"; }

 private:
  [[nodiscard]] EgoMotion fit(const Correspondences& c, cv::Size frame);

  EstimatorConfig config_;
  int need_;  // correspondences the fit is tried on at least
  CorrespondenceFinder klt_;
  std::unique_ptr<DescriptorCandidate> descriptor_;
  std::unique_ptr<FourierMellinEstimator> coarse_;
  TwoPassScratch two_pass_;
  RansacScratch ransac_;
  Warp last_;              // the last believed warp ...
  int last_index_ = -1;    // ... and the index of its current frame (-1: none)
};

/// The hybrid estimator for `config` (make_estimator's case). Throws ConfigError for a bad config.
[[nodiscard]] std::unique_ptr<EgoMotionEstimator> make_hybrid_estimator(const EstimatorConfig& config);

}  // namespace egotrack
