#include "egotrack/registration/verification.hpp"

#include <algorithm>
#include <array>
#include <cmath>

#include <fmt/format.h>

#include "egotrack/core/warp.hpp"

namespace egotrack {

namespace {

// Absolute grey differences in quarter levels: the median without storing the samples.
constexpr int kBins = 256 * 4;
using Histogram = std::array<int, kBins>;

void add(Histogram& h, double d) { ++h[std::min(kBins - 1, static_cast<int>(d * 4.0))]; }

double median(const Histogram& h, int n) {
  int seen = 0;
  for (int i = 0; i < kBins; ++i) {
    seen += h[i];
    if (2 * seen >= n) return (i + 0.5) / 4.0;
  }
  return 0.0;
}

}  // namespace

PhotometricResidual photometric_residual(const Warp& warp, const cv::Mat& prev, const cv::Mat& cur) {
  PhotometricResidual r;
  if (prev.empty() || prev.size() != cur.size() || prev.type() != CV_8UC1 || cur.type() != CV_8UC1) return r;
  // About 2000 samples whatever the size: the medians are then within a fraction of a grey
  // level, for ~0.1 ms at 320x240.
  const int step = std::max(2, static_cast<int>(std::sqrt(prev.total() / 2000.0)));
  // H_cur_prev is the warp itself for these models; the others need the full map.
  const bool exact_h = warp.model == WarpModelKind::Similarity || warp.model == WarpModelKind::Affine ||
                       warp.model == WarpModelKind::Homography;
  const cv::Matx33d& H = warp.H_cur_prev;
  const int w = cur.cols, h = cur.rows;
  Histogram warped{}, still{};
  int in = 0, all = 0;
  for (int y = step / 2; y < h; y += step) {
    const std::uint8_t* p = prev.ptr<std::uint8_t>(y);
    const std::uint8_t* c0 = cur.ptr<std::uint8_t>(y);
    for (int x = step / 2; x < w; x += step) {
      ++all;
      cv::Point2d m;
      if (exact_h) {
        const double w3 = H(2, 0) * x + H(2, 1) * y + H(2, 2);
        if (!(std::abs(w3) > 1e-12)) continue;
        m = {(H(0, 0) * x + H(0, 1) * y + H(0, 2)) / w3, (H(1, 0) * x + H(1, 1) * y + H(1, 2)) / w3};
      } else {
        m = warp.map(cv::Point2d(x, y));
      }
      if (!(m.x >= 0 && m.y >= 0 && m.x < w - 1 && m.y < h - 1)) continue;
      const int xi = static_cast<int>(m.x), yi = static_cast<int>(m.y);
      const double fx = m.x - xi, fy = m.y - yi;
      const std::uint8_t* a = cur.ptr<std::uint8_t>(yi);
      const std::uint8_t* b = cur.ptr<std::uint8_t>(yi + 1);
      const double v = (1 - fy) * ((1 - fx) * a[xi] + fx * a[xi + 1]) + fy * ((1 - fx) * b[xi] + fx * b[xi + 1]);
      add(warped, std::abs(v - p[x]));
      add(still, std::abs(static_cast<double>(c0[x]) - p[x]));
      ++in;
    }
  }
  if (in > 0) {
    r.warped = median(warped, in);
    r.still = median(still, in);
  }
  r.shared = all > 0 ? static_cast<double>(in) / all : 0.0;
  return r;
}

std::optional<std::string> check_motion(const MotionCandidate& c, cv::Size frame, const VerifyConfig& cfg) {
  const EgoMotion& m = *c.motion;
  const Correspondences& corr = *c.correspondences;
  if (!m.ok) return m.message.empty() ? std::string("not ok") : m.message;
  const bool images = c.prev && c.cur && !c.prev->empty() && !c.cur->empty();
  const PhotometricResidual pr = images ? photometric_residual(m.warp, *c.prev, *c.cur) : PhotometricResidual{};
  // What can be tracked or matched at all: the corners and correspondences in the shared view.
  const double shared = images ? pr.shared : 1.0;
  int n = static_cast<int>(corr.size());
  if (images) {
    n = 0;
    const double w = frame.width, h = frame.height;
    for (const auto& p : corr.prev) {
      const cv::Point2d q = m.warp.map(cv::Point2d(p));
      n += q.x >= 0 && q.y >= 0 && q.x < w && q.y < h ? 1 : 0;
    }
  }
  const int all = static_cast<int>(corr.size());
  if (c.tracked && corr.features > 0 && all < cfg.min_tracked_share * corr.features * shared) {
    return fmt::format("{} of {} corners tracked (forward-backward), below {:.0f} % of the {:.0f} % in the shared view",
                       all, corr.features, 100 * cfg.min_tracked_share, 100 * shared);
  }
  if (m.inliers < cfg.min_inliers) return fmt::format("{} inliers, need {}", m.inliers, cfg.min_inliers);
  if ((c.tracked || !images) && m.inliers < cfg.min_inlier_share * std::max(1, n)) {
    return fmt::format("{} inliers of {} correspondences in the shared view, below {:.0f} %", m.inliers, n,
                       100 * cfg.min_inlier_share);
  }
  if (c.coarse) {
    const double d = mean_grid_error(m.warp, *c.coarse, frame, std::max(8, frame.width / 16));
    if (d > cfg.max_disagreement) {
      return fmt::format("fine warp {:.1f} px from the coarse one (at most {:.1f})", d, cfg.max_disagreement);
    }
  }
  if (images) {
    if (auto why = photometric_failure(m.warp, pr, frame, cfg)) return why;
  }
  return std::nullopt;
}

std::optional<std::string> photometric_failure(const Warp& warp, const PhotometricResidual& r, cv::Size frame,
                                               const VerifyConfig& cfg) {
  if (cfg.max_residual_ratio <= 0) return std::nullopt;
  if (r.shared <= 0) return std::string("the warp maps none of prev into cur");
  const double motion = mean_grid_error(warp, Warp::identity(warp.model), frame, std::max(8, frame.width / 16));
  // Below a grey level of difference without motion there is nothing to judge (a blank view).
  if (motion < cfg.residual_min_motion || r.still < 1.0) return std::nullopt;
  if (r.warped > cfg.max_residual_ratio * r.still) {
    return fmt::format("photometric: the warp (moving the view {:.1f} px) leaves {:.1f} grey levels, no motion {:.1f} "
                       "(more than {:.0f} %)",
                       motion, r.warped, r.still, 100 * cfg.max_residual_ratio);
  }
  return std::nullopt;
}

}  // namespace egotrack
