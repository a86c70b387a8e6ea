#include "egotrack/registration/config.hpp"

#include "core/config_walk.hpp"

namespace egotrack {

void validate(const FeatureConfig& c) { config_walk::check_keys(c); }
void validate(const EstimatorConfig& c) { config_walk::check_keys(c); }

}  // namespace egotrack
