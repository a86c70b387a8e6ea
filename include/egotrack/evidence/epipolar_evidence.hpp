#pragma once
/// @file evidence/epipolar_evidence.hpp
/// Motion evidence for a camera that moves through depth: dense flow between consecutive
/// frames, held against the background's epipolar geometry (EgoMotion::epipolar, from the
/// epipolar estimator). A static point's match lies on its epipolar line whatever its depth
/// (Jung et al.'s split, per pixel), and with the camera's rotation and translation only on
/// the segment of it between the image of infinite depth (K R K^-1 x) and that of the nearest
/// plausible depth (Kundu, Krishna & Sivaswamy, IROS 2009): motion off the segment (off the
/// line, toward the epipole under forward motion, or beyond the nearest depth) is motion of
/// its own. Without R and t (no K) only the distance from the line counts; where the geometry
/// is degenerate (a rotating camera: EpipolarGeometry::pure_rotation) or missing, the residual
/// of the flow after the 2-D warp is the evidence instead, and MotionEvidence::model says so.

#include <memory>
#include <string_view>

#include "egotrack/core/types.hpp"
#include "egotrack/evidence/config.hpp"
#include "egotrack/evidence/evidence_model.hpp"

namespace egotrack {

/// The "epipolar" evidence model. Reuses every buffer once the frame size is fixed.
class EpipolarEvidence final : public EvidenceModel {
 public:
  /// Throws ConfigError for a bad config.
  explicit EpipolarEvidence(const EpipolarEvidenceConfig& config = {});
  ~EpipolarEvidence() override;
  EpipolarEvidence(const EpipolarEvidence&) = delete;
  EpipolarEvidence& operator=(const EpipolarEvidence&) = delete;

  /// diff = min(1, max(0, distance - flow_noise) / saturation), the distance (pixels) of
  /// prev's pixel + its flow from the static range; 0 where the flow is unreliable
  /// (forward-backward disagreement above fb_tolerance) or outside the valid region.
  const MotionEvidence& compute(const Frame& prev, const Frame& cur, const EgoMotion& ego) override;
  [[nodiscard]] std::string_view name() const override { return "epipolar"; }

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace egotrack
