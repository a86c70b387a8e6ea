#include "egotrack/registration/estimator.hpp"

#include <fmt/format.h>

#include "egotrack/registration/epipolar.hpp"
#include "egotrack/core/error.hpp"
#include "egotrack/registration/fourier_mellin.hpp"
#include "egotrack/registration/hybrid.hpp"
#include "egotrack/registration/ransac.hpp"
#include "egotrack/registration/three_best.hpp"
#include "egotrack/registration/two_pass.hpp"

namespace egotrack {

std::unique_ptr<EgoMotionEstimator> make_estimator(const EstimatorConfig& config) {
  validate(config);
  switch (config.kind) {
    case EstimatorKind::TwoPass: return std::make_unique<TwoPassEstimator>(config);
    case EstimatorKind::ThreeBest: return std::make_unique<ThreeBestEstimator>(config);
    case EstimatorKind::Ransac: return std::make_unique<RansacEstimator>(config);
    case EstimatorKind::Epipolar: return make_epipolar_estimator(config);
    case EstimatorKind::FourierMellin: return make_fourier_mellin_estimator(config);
    case EstimatorKind::Hybrid: return make_hybrid_estimator(config);
  }
  throw ConfigError(fmt::format("estimator '{}' is not available in this build", to_string(config.kind)));
}

}  // namespace egotrack
