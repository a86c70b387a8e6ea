#include "egotrack/registration/verification.hpp"

#include <algorithm>

#include <fmt/format.h>

#include "egotrack/core/warp.hpp"

namespace egotrack {

std::optional<std::string> check_motion(const MotionCandidate& c, cv::Size frame, const VerifyConfig& cfg) {
  const EgoMotion& m = *c.motion;
  const Correspondences& corr = *c.correspondences;
  if (!m.ok) return m.message.empty() ? std::string("not ok") : m.message;
  const int n = static_cast<int>(corr.size());
  if (c.tracked && corr.features > 0 && n < cfg.min_tracked_share * corr.features) {
    return fmt::format("{} of {} corners tracked (forward-backward), below {:.0f} %", n, corr.features,
                       100 * cfg.min_tracked_share);
  }
  if (m.inliers < cfg.min_inliers) return fmt::format("{} inliers, need {}", m.inliers, cfg.min_inliers);
  if (m.inliers < cfg.min_inlier_share * std::max(1, n)) {
    return fmt::format("{} inliers of {} correspondences, below {:.0f} %", m.inliers, n, 100 * cfg.min_inlier_share);
  }
  if (c.coarse) {
    const double d = mean_grid_error(m.warp, *c.coarse, frame, std::max(8, frame.width / 16));
    if (d > cfg.max_disagreement) {
      return fmt::format("fine warp {:.1f} px from the coarse one (at most {:.1f})", d, cfg.max_disagreement);
    }
  }
  return std::nullopt;
}

}  // namespace egotrack
