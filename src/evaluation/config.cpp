#include "egotrack/evaluation/config.hpp"

#include "core/config_walk.hpp"

namespace egotrack {

void validate(const EvaluationConfig& c) { config_walk::check_keys(c); }

}  // namespace egotrack
