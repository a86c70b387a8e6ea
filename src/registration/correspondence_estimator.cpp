#include "egotrack/registration/correspondence_estimator.hpp"

#include <algorithm>
#include <string>

#include <fmt/format.h>

#include "egotrack/core/warp.hpp"
#include "registration/failed_motion.hpp"
#include "registration/fit_checks.hpp"

namespace egotrack {

CorrespondenceEstimator::CorrespondenceEstimator(const FeatureConfig& features, WarpModelKind model,
                                                 int min_correspondences)
    : finder_(features), model_(model), min_correspondences_(min_correspondences), checks_(fit_checks(features, model)) {}

CorrespondenceEstimator::CorrespondenceEstimator(const EstimatorConfig& config)
    : CorrespondenceEstimator((validate(config), config.features), config.model,
                              std::max(config.features.min_correspondences, min_correspondences(config.model))) {}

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
    }
    e.features = c.features;
  }
  e.estimator = std::string(name());
  return e;
}

}  // namespace egotrack
