#pragma once
/// @file descriptor_candidate.hpp (private)
/// ORB matching + RANSAC, checked (verification.hpp) on the pair's frames: the hybrid's last
/// candidate and the fallback of the estimators on KLT correspondences (ego.verify.fallback).
/// Descriptor matches do not depend on how far LK's pyramid reaches.

#include <optional>
#include <span>
#include <string>
#include <vector>

#include "egotrack/core/types.hpp"
#include "egotrack/registration/config.hpp"
#include "egotrack/registration/features.hpp"
#include "egotrack/registration/ransac.hpp"

namespace egotrack {

class DescriptorCandidate {
 public:
  /// ego.hybrid.descriptor_features ORB keypoints, config.model fitted by ego.ransac, checked by
  /// ego.verify.
  explicit DescriptorCandidate(const EstimatorConfig& config);
  /// The motion from prev to cur when it passes the checks, else nullopt with the reason in
  /// `why`. Precondition: frames of the same size, non-empty.
  [[nodiscard]] std::optional<EgoMotion> estimate(const Frame& prev, const Frame& cur, std::string& why);
  void set_excluded_regions(std::span<const cv::Rect2d> regions_prev) { orb_.set_excluded_regions(regions_prev); }

 private:
  WarpModelKind model_;
  RansacConfig ransac_config_;
  VerifyConfig verify_;
  int need_;
  CorrespondenceFinder orb_;
  RansacScratch ransac_;
  std::vector<cv::Point2f> inliers_, hull_;
};

}  // namespace egotrack
