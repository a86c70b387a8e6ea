#include "egotrack/video/config.hpp"

#include "core/config_walk.hpp"

namespace egotrack {

void validate(const RenderConfig& c) { config_walk::check_keys(c); }

}  // namespace egotrack
