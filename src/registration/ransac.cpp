#include "egotrack/registration/ransac.hpp"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>
#include <opencv2/calib3d.hpp>

#include "egotrack/core/warp.hpp"
#include "core/warp_detail.hpp"
#include "registration/failed_motion.hpp"

namespace egotrack {

EgoMotion fit_ransac(const Correspondences& corr, WarpModelKind model, const RansacConfig& cfg, cv::Size frame,
                     RansacScratch& s) {
  const int n = static_cast<int>(corr.size());
  // RANSAC's minimal samples: 2 (similarity), 3 (affine), 4 (homography and the
  // homography-seeded models); a bilinear / pseudo-perspective refit needs its own minimum too.
  const int need = std::max(model == WarpModelKind::Similarity ? 2 : model == WarpModelKind::Affine ? 3 : 4,
                            min_correspondences(model));
  if (n < need) {
    return failed_motion(model, fmt::format("{} correspondences, RANSAC {} needs {}", n, to_string(model), need), n);
  }
  // Headers over the vectors: no copies.
  const cv::Mat p(n, 1, CV_32FC2, const_cast<cv::Point2f*>(corr.prev.data()));
  const cv::Mat q(n, 1, CV_32FC2, const_cast<cv::Point2f*>(corr.cur.data()));
  std::optional<Warp> w;
  switch (model) {
    case WarpModelKind::Affine:
    case WarpModelKind::Similarity: {
      const cv::Mat A = model == WarpModelKind::Affine
                            ? cv::estimateAffine2D(p, q, s.inlier_mask, cv::RANSAC, cfg.threshold,
                                                   static_cast<std::size_t>(cfg.max_iters), cfg.confidence)
                            : cv::estimateAffinePartial2D(p, q, s.inlier_mask, cv::RANSAC, cfg.threshold,
                                                          static_cast<std::size_t>(cfg.max_iters), cfg.confidence);
      if (A.empty()) break;
      const cv::Matx23d a(A);
      if (model == WarpModelKind::Affine) {
        w = detail::warp_from_params(model, std::array<double, 6>{a(0, 0), a(0, 1), a(0, 2), a(1, 0), a(1, 1), a(1, 2)});
      } else {
        w = detail::warp_from_params(model, std::array<double, 4>{a(0, 0), a(1, 0), a(0, 2), a(1, 2)});
      }
      break;
    }
    case WarpModelKind::Homography:
    case WarpModelKind::Bilinear:
    case WarpModelKind::PseudoPerspective: {
      const cv::Mat H = cv::findHomography(p, q, cv::RANSAC, cfg.threshold, s.inlier_mask, cfg.max_iters, cfg.confidence);
      if (H.empty()) break;
      if (model == WarpModelKind::Homography) {
        const cv::Matx33d h = cv::Matx33d(H) * (1.0 / H.at<double>(2, 2));
        w = detail::warp_from_params(model, std::array<double, 8>{h(0, 0), h(0, 1), h(0, 2), h(1, 0), h(1, 1), h(1, 2),
                                                                  h(2, 0), h(2, 1)});
      } else {
        const auto* m = s.inlier_mask.ptr<std::uint8_t>();
        s.use.assign(m, m + n);
        w = fit_warp(model, corr.prev, corr.cur, s.use, frame);
      }
      break;
    }
  }
  if (!w) return failed_motion(model, fmt::format("RANSAC found no {} model in {} correspondences", to_string(model), n), n);
  EgoMotion e;
  e.warp = *w;
  e.ok = true;
  e.matches = n;
  const auto* m = s.inlier_mask.ptr<std::uint8_t>();
  double ss = 0;
  int k = 0;
  for (int i = 0; i < n; ++i) {
    if (!m[i]) continue;
    const cv::Point2d d = w->map(corr.prev[i]) - cv::Point2d(corr.cur[i]);
    ss += d.x * d.x + d.y * d.y;
    ++k;
  }
  e.inliers = k;
  e.rms = k ? std::sqrt(ss / k) : 0.0;
  e.confidence = static_cast<double>(k) / n;
  return e;
}

EgoMotion fit_ransac(const Correspondences& corr, WarpModelKind model, const RansacConfig& cfg, cv::Size frame) {
  RansacScratch scratch;
  return fit_ransac(corr, model, cfg, frame, scratch);
}

}  // namespace egotrack
