#include "egotrack/evidence/evidence_model.hpp"

#include "core/config_walk.hpp"
#include "egotrack/evidence/background_evidence.hpp"
#include "egotrack/evidence/compensation.hpp"
#include "egotrack/evidence/flow_evidence.hpp"
#include "egotrack/evidence/epipolar_evidence.hpp"

namespace egotrack {
namespace {

/// evidence.kind = auto: both models, and a per-segment choice with hysteresis on the
/// exponentially smoothed homography residual (a few frames, so one odd pair does not flip it).
class AutoEvidence final : public EvidenceModel {
 public:
  AutoEvidence(const EvidenceConfig& evidence, const CompensationConfig& compensation)
      : difference_(compensation), epipolar_(evidence.epipolar), threshold_(evidence.auto_residual) {}

  const MotionEvidence& compute(const Frame& prev, const Frame& cur, const EgoMotion& ego) override {
    const EpipolarGeometry& g = ego.epipolar;
    if (ego.ok && g.ok) {
      const double r = g.pure_rotation ? 0.0 : g.homography_residual;
      smoothed_ = smoothed_ < 0 ? r : 0.7 * smoothed_ + 0.3 * r;
      if (!depth_ && smoothed_ > threshold_) depth_ = true;
      if (depth_ && smoothed_ < 0.7 * threshold_) depth_ = false;
    }
    // A shallow copy (cv::Mat headers share the pixels) that carries the choice.
    evidence_ = depth_ ? epipolar_.compute(prev, cur, ego) : difference_.compute(prev, cur, ego);
    evidence_.model = depth_ ? "auto: " + evidence_.model : std::string("auto: difference");
    return evidence_;
  }
  void reset() override {
    smoothed_ = -1;
    depth_ = false;
    difference_.reset();
    epipolar_.reset();
  }
  [[nodiscard]] std::string_view name() const override { return "auto"; }

 private:
  Compensator difference_;
  EpipolarEvidence epipolar_;
  double threshold_;
  double smoothed_ = -1;
  bool depth_ = false;
  MotionEvidence evidence_;
};

}  // namespace

void validate(const EvidenceConfig& c) { config_walk::check_keys(c); }

std::unique_ptr<EvidenceModel> make_evidence_model(const EvidenceConfig& evidence,
                                                   const CompensationConfig& compensation) {
  validate(evidence);
  switch (evidence.kind) {
    case EvidenceKind::Difference: return std::make_unique<Compensator>(compensation);
    case EvidenceKind::Flow: return std::make_unique<FlowEvidence>(evidence.flow, compensation);
    case EvidenceKind::Epipolar: return std::make_unique<EpipolarEvidence>(evidence.epipolar);
    case EvidenceKind::Auto: return std::make_unique<AutoEvidence>(evidence, compensation);
    case EvidenceKind::Background: return std::make_unique<BackgroundEvidence>(evidence.background, compensation);
  }
  throw ConfigError("evidence.kind: unknown model", "evidence.kind");
}

}  // namespace egotrack
