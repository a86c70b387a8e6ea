#include "egotrack/evidence/config.hpp"

#include "core/config_walk.hpp"

namespace egotrack {

void validate(const CompensationConfig& c) { config_walk::check_keys(c); }
void validate(const DetectionConfig& c) { config_walk::check_keys(c); }
void validate(const FlowEvidenceConfig& c) { config_walk::check_keys(c); }
void validate(const BackgroundEvidenceConfig& c) { config_walk::check_keys(c); }
void validate(const EpipolarEvidenceConfig& c) { config_walk::check_keys(c); }

}  // namespace egotrack
