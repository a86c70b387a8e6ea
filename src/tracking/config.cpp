#include "egotrack/tracking/config.hpp"

#include "core/config_walk.hpp"

namespace egotrack {

void validate(const ParticleFilterConfig& c) { config_walk::check_keys(c); }
void validate(const ClusterConfig& c) { config_walk::check_keys(c); }
void validate(const TrackManagerConfig& c) { config_walk::check_keys(c); }

}  // namespace egotrack
