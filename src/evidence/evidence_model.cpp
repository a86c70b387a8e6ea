#include "egotrack/evidence/evidence_model.hpp"

#include "core/config_walk.hpp"
#include "egotrack/evidence/compensation.hpp"
#include "egotrack/evidence/flow_evidence.hpp"

namespace egotrack {

void validate(const EvidenceConfig& c) { config_walk::check_keys(c); }

std::unique_ptr<EvidenceModel> make_evidence_model(const EvidenceConfig& evidence,
                                                   const CompensationConfig& compensation) {
  validate(evidence);
  switch (evidence.kind) {
    case EvidenceKind::Difference: return std::make_unique<Compensator>(compensation);
    case EvidenceKind::Flow: return std::make_unique<FlowEvidence>(evidence.flow, compensation);
  }
  throw ConfigError("evidence.kind: unknown model", "evidence.kind");
}

}  // namespace egotrack
