#include "egotrack/stereo/config.hpp"

#include "core/config_walk.hpp"

namespace egotrack {

void validate(const StereoConfig& c) { config_walk::check_keys(c); }

}  // namespace egotrack
