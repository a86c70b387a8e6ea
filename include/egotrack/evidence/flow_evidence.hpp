#pragma once
/// @file evidence/flow_evidence.hpp
/// The mono residual-flow evidence: dense flow (dense_flow.hpp) from the current frame to the
/// ego-warped previous one. What the camera's motion explains is gone after the warp, so what
/// remains is the objects' own motion plus registration noise; a rigidly moving body has that
/// residual flow over its whole surface, where the frame difference lights only its edges.

#include <memory>
#include <string_view>

#include "egotrack/core/types.hpp"
#include "egotrack/evidence/config.hpp"
#include "egotrack/evidence/evidence_model.hpp"

namespace egotrack {

/// The "flow" evidence model. Per pixel p of the current frame with residual flow f(p):
/// e = max(0, |f| - noise_factor * noise), evidence = e / (e + scale), where noise is the
/// noise_quantile of |f| over the reliable valid region (at least min_noise): the registration
/// noise of this frame pair, so that misregistration is not taken for motion. Evidence is 0
/// outside R (the compensation margin applies), where the forward-backward error exceeds
/// consistency + consistency_relative |f| (occlusions, made-up flow) and where the patch has
/// less texture than min_texture. Every buffer is reused once the size is fixed.
class FlowEvidence final : public EvidenceModel {
 public:
  /// Throws ConfigError for a bad config (`compensation` gives margin and keep_raw_diff).
  explicit FlowEvidence(const FlowEvidenceConfig& config = {}, const CompensationConfig& compensation = {});
  ~FlowEvidence() override;
  FlowEvidence(FlowEvidence&&) noexcept;
  FlowEvidence& operator=(FlowEvidence&&) noexcept;
  FlowEvidence(const FlowEvidence&) = delete;
  FlowEvidence& operator=(const FlowEvidence&) = delete;

  const MotionEvidence& compute(const Frame& prev, const Frame& cur, const EgoMotion& ego) override;
  [[nodiscard]] std::string_view name() const override { return "flow"; }

  /// The residual flow of the last call, CV_32FC2 (current frame -> warped previous frame).
  [[nodiscard]] const cv::Mat& flow() const;
  /// The noise level of the last call, pixels.
  [[nodiscard]] double noise() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace egotrack
