#pragma once
/// @file fit_checks.hpp (private)
/// Whether a warp fitted on correspondences can be believed: the checks every correspondence
/// estimator's fit passes before it is ok. A fit of exactly the model's minimal sample always
/// succeeds (pure noise gives rms 1e-14 from 3 points), so a fit needs more support than that,
/// a minimum share of the correspondences, and an rms that is not exactly zero from few points.
/// These judge the fit from its own correspondences only; the checks that judge a finished
/// estimate from outside (shared view, photometric residual; the correspondence estimators
/// and the hybrid apply them, with the fallback candidates) are in
/// egotrack/registration/verification.hpp.

#include <algorithm>
#include <optional>
#include <string>

#include <fmt/format.h>

#include "egotrack/core/types.hpp"
#include "egotrack/core/warp.hpp"
#include "egotrack/registration/config.hpp"
#include "egotrack/registration/correspondence_estimator.hpp"

namespace egotrack {

[[nodiscard]] inline FitChecks fit_checks(const FeatureConfig& f, WarpModelKind model) {
  FitChecks c;
  c.minimal = min_correspondences(model);
  // Three minimal samples: on independent noise frames two-pass found exact-ish fits of 6 of
  // 18 KLT correspondences (rms 0.6 px), twice the affine's sample.
  c.min_inliers = std::max(f.min_inliers == 0 ? 3 * c.minimal : f.min_inliers, c.minimal + 1);
  c.min_inlier_share = f.min_inlier_share;
  return c;
}

/// Why the fit `e` (ok) cannot be believed, or nullopt. An rms below 1e-9 px from fewer than
/// four minimal samples is an exact fit of too few points: real correspondences (KLT's
/// sub-pixel tracks, descriptor matches) always leave a residual.
[[nodiscard]] inline std::optional<std::string> implausible_fit(const EgoMotion& e, const FitChecks& c) {
  if (e.inliers < c.min_inliers) {
    return fmt::format("{} inliers of {} correspondences, need {} (the model's minimal sample is {})", e.inliers,
                       e.matches, c.min_inliers, c.minimal);
  }
  if (e.matches > 0 && e.inliers < c.min_inlier_share * e.matches) {
    return fmt::format("{} inliers of {} correspondences, below the share {}", e.inliers, e.matches,
                       c.min_inlier_share);
  }
  if (e.rms < 1e-9 && e.inliers < 4 * c.minimal) {
    return fmt::format("an exact fit (rms {:.1e} px) of only {} inliers", e.rms, e.inliers);
  }
  return std::nullopt;
}

}  // namespace egotrack
