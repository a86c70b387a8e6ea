#include "registration/descriptor_candidate.hpp"

#include <algorithm>
#include <opencv2/imgproc.hpp>

#include <fmt/format.h>

#include "egotrack/core/warp.hpp"
#include "egotrack/registration/verification.hpp"

namespace egotrack {
namespace {

FeatureConfig orb_config(const EstimatorConfig& c) {
  FeatureConfig f = c.features;
  f.kind = FeatureKind::Orb;
  f.max_features = c.hybrid.descriptor_features;
  return f;
}

}  // namespace

DescriptorCandidate::DescriptorCandidate(const EstimatorConfig& config)
    : model_(config.model),
      ransac_config_(config.ransac),
      verify_(config.verify),
      need_(std::max(config.features.min_correspondences, min_correspondences(config.model))),
      orb_(orb_config(config)) {}

std::optional<EgoMotion> DescriptorCandidate::estimate(const Frame& prev, const Frame& cur, std::string& why) {
  const Correspondences& c = orb_.find(prev, cur);
  if (static_cast<int>(c.size()) < need_) {
    why = fmt::format("{} ORB matches, need {}", c.size(), need_);
    return std::nullopt;
  }
  EgoMotion e = fit_ransac(c, model_, ransac_config_, cur.size(), ransac_);
  e.features = c.features;
  if (auto reason = check_motion({&e, &c, false, nullptr, &prev.gray, &cur.gray}, cur.size(), verify_)) {
    why = std::move(*reason);
    return std::nullopt;
  }
  // Inliers from one small patch (a textured spot, a mover) fix the warp only there and let it
  // run wild elsewhere, while passing the other checks (docs/registration.md, "Big steps").
  const auto* m = ransac_.inlier_mask.ptr<std::uint8_t>();
  inliers_.clear();
  for (std::size_t i = 0; i < c.size() && m; ++i) {
    if (m[i]) inliers_.push_back(c.cur[i]);
  }
  if (inliers_.size() >= 3) cv::convexHull(inliers_, hull_);
  const double spread = inliers_.size() >= 3 ? cv::contourArea(hull_) / cur.size().area() : 0.0;
  if (spread < verify_.min_inlier_spread) {
    why = fmt::format("the {} inliers cover {:.1f} % of the frame, below {:.1f} %", e.inliers, 100 * spread,
                      100 * verify_.min_inlier_spread);
    return std::nullopt;
  }
  return e;
}

}  // namespace egotrack
