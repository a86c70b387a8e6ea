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
#include <optional>
#include <span>
#include <string_view>
#include <vector>

#include "egotrack/core/types.hpp"
#include "egotrack/evidence/config.hpp"
#include "egotrack/evidence/evidence_model.hpp"

namespace egotrack {

/// The ground as a plane in the current camera's coordinates: n . X = d (n unit, pointing
/// down, toward the ground; d > 0 in the translation's units: metres with the IMU, else the
/// camera's step), fitted to the background matches below the principal point.
struct GroundPlane {
  cv::Vec3d n{0, 1, 0};
  double d = 1.0;
  int inliers = 0;  ///< Matches on it.
  /// The plane's homography from prev to cur for the pair X_cur = R X_prev + t.
  [[nodiscard]] cv::Matx33d homography(const cv::Matx33d& K, const cv::Matx33d& R, const cv::Vec3d& t) const;
  /// Depth (along the optical axis, cur camera) at which pixel (x, y)'s ray meets the ground;
  /// nullopt for rays at or above the horizon.
  [[nodiscard]] std::optional<double> depth_at(const cv::Matx33d& K_inv, double x, double y) const;
};

/// Triangulates the background matches (foreground[i] == 0) of a calibrated pair
/// (X_cur = R X_prev + t) and fits the ground by RANSAC (fixed seed) among those below the
/// principal point: the plane whose homography takes the most of them within `tolerance`
/// pixels of their match, whose normal is within 25 degrees of the camera's down axis (a camera that
/// looks along the ground, as on a car or a robot). nullopt with fewer than `min_inliers`.
[[nodiscard]] std::optional<GroundPlane> fit_ground_plane(std::span<const cv::Point2f> prev,
                                                          std::span<const cv::Point2f> cur,
                                                          std::span<const std::uint8_t> foreground,
                                                          const cv::Matx33d& K, const cv::Matx33d& R,
                                                          const cv::Vec3d& t, double tolerance = 0.5,
                                                          int min_inliers = 12);

/// The "epipolar" evidence model. Reuses every buffer once the frame size is fixed.
class EpipolarEvidence final : public EvidenceModel {
 public:
  /// Throws ConfigError for a bad config.
  explicit EpipolarEvidence(const EpipolarEvidenceConfig& config = {});
  ~EpipolarEvidence() override;
  EpipolarEvidence(const EpipolarEvidence&) = delete;
  EpipolarEvidence& operator=(const EpipolarEvidence&) = delete;

  /// diff = min(1, max(0, distance - noise) / saturation), the distance (pixels) of prev's
  /// pixel + its flow from the static range (with ground_bound, no farther than the fitted
  /// ground along the pixel's ray); noise = flow_noise + relative_noise * parallax +
  /// texture_noise / weakest gradient. 0 where the flow is unreliable
  /// (forward-backward disagreement above fb_tolerance) or outside the valid region. With
  /// three_frame, also the distance from where the last pair's depth (rescaled to this pair's
  /// translation) predicts the pixel, less both pairs' noise, where the last call was the pair
  /// just before (prev is its cur) and both were calibrated.
  const MotionEvidence& compute(const Frame& prev, const Frame& cur, const EgoMotion& ego) override;
  /// Forgets the last pair (three_frame: the next call is a sequence's first pair again).
  void reset() override;
  [[nodiscard]] std::string_view name() const override { return "epipolar"; }

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace egotrack
