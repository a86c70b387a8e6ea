#include "egotrack/registration/correspondence_estimator.hpp"

#include <algorithm>
#include <string>

#include <fmt/format.h>

#include "egotrack/core/warp.hpp"
#include "egotrack/registration/verification.hpp"
#include "registration/descriptor_candidate.hpp"
#include "registration/failed_motion.hpp"
#include "registration/fit_checks.hpp"

namespace egotrack {

CorrespondenceEstimator::CorrespondenceEstimator(const FeatureConfig& features, WarpModelKind model,
                                                 int min_correspondences)
    : finder_(features), model_(model), min_correspondences_(min_correspondences), checks_(fit_checks(features, model)) {}

CorrespondenceEstimator::CorrespondenceEstimator(const EstimatorConfig& config)
    : CorrespondenceEstimator((validate(config), config.features), config.model,
                              std::max(config.features.min_correspondences, min_correspondences(config.model))) {
  verify_ = config.verify;
  if (config.verify.fallback && config.features.kind == FeatureKind::Klt) {
    fallback_ = std::make_unique<DescriptorCandidate>(config);
  }
}

CorrespondenceEstimator::~CorrespondenceEstimator() = default;

void CorrespondenceEstimator::set_excluded_regions(std::span<const cv::Rect2d> regions_prev) {
  finder_.set_excluded_regions(regions_prev);
  if (fallback_) fallback_->set_excluded_regions(regions_prev);
}

EgoMotion CorrespondenceEstimator::estimate(const Frame& prev, const Frame& cur) {
  EgoMotion e;
  if (prev.empty() || cur.empty() || prev.size() != cur.size()) {
    e = failed_motion(model_, "frames empty or of different size", 0);
  } else {
    const Correspondences& c = finder_.find(prev, cur);
    last_ = &c;
    if (static_cast<int>(c.size()) < min_correspondences_) {
      e = failed_motion(model_,
                        fmt::format("{} correspondences ({} features), need {}", c.size(), c.features,
                                    min_correspondences_),
                        static_cast<int>(c.size()));
    } else {
      e = fit(c, cur.size());
      if (e.ok) {
        if (auto why = implausible_fit(e, checks_)) {
          e.ok = false;
          e.message = std::move(*why);
        }
      }
      if (e.ok && verify_) {
        const PhotometricResidual r = photometric_residual(e.warp, prev.gray, cur.gray);
        if (auto why = photometric_failure(e.warp, r, cur.size(), *verify_)) {
          e.ok = false;
          e.message = std::move(*why);
        }
      }
    }
    e.features = c.features;
    if (!e.ok && fallback_) {
      // Try the next candidate before writing ok = false (docs/registration.md, "Big steps").
      std::string why;
      if (auto d = fallback_->estimate(prev, cur, why)) {
        d->message = fmt::format("{} (klt: {})", "orb + ransac", e.message);
        e = std::move(*d);
      } else {
        e.message += fmt::format("; orb + ransac: {}", why);
      }
    }
  }
  e.estimator = std::string(name());
  return e;
}

}  // namespace egotrack
