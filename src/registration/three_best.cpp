#include "egotrack/registration/three_best.hpp"

#include <cmath>
#include <optional>
#include <vector>

#include <Eigen/Dense>
#include <fmt/format.h>

#include "egotrack/core/error.hpp"
#include "egotrack/core/warp.hpp"
#include "core/warp_detail.hpp"
#include "registration/failed_motion.hpp"

namespace egotrack {
namespace {

double triangle_area(const cv::Point2f& a, const cv::Point2f& b, const cv::Point2f& c) {
  return 0.5 * std::abs(double(b.x - a.x) * double(c.y - a.y) - double(c.x - a.x) * double(b.y - a.y));
}

EgoMotion failed(std::string message, int matches) {
  return failed_motion(WarpModelKind::Affine, std::move(message), matches);
}

// Matches within agree_px of w: the mask, their count and residual sum of squares.
int agreeing(const Correspondences& c, const Warp& w, double agree_px, std::vector<std::uint8_t>& mask, double& ss) {
  const int n = static_cast<int>(c.size());
  mask.assign(static_cast<std::size_t>(n), 0);
  ss = 0;
  int agree = 0;
  for (int t = 0; t < n; ++t) {
    const cv::Point2d d = w.map(c.prev[t]) - cv::Point2d(c.cur[t]);
    const double r2 = d.x * d.x + d.y * d.y;
    if (r2 < agree_px * agree_px) ss += r2, ++agree, mask[static_cast<std::size_t>(t)] = 1;
  }
  return agree;
}

// The least-squares warp of `model` on the matches agreeing with e's warp, iterated while no
// fewer agree and the set changes; e is replaced only by a refit that keeps its support.
void refine(const Correspondences& c, double agree_px, WarpModelKind model, cv::Size frame, EgoMotion& e) {
  std::vector<std::uint8_t> mask, next;
  double ss = 0;
  agreeing(c, e.warp, agree_px, mask, ss);
  for (int pass = 0; pass < 3; ++pass) {
    const auto w = fit_warp(model, c.prev, c.cur, mask, frame);
    if (!w) return;
    const int agree = agreeing(c, *w, agree_px, next, ss);
    if (agree < e.inliers) return;
    e.warp = *w;
    e.inliers = agree;
    e.rms = agree ? std::sqrt(ss / agree) : 0.0;
    e.confidence = static_cast<double>(agree) / static_cast<double>(c.size());
    if (next == mask) return;
    std::swap(mask, next);
  }
}

}  // namespace

std::optional<Warp> affine_from_three(const std::array<cv::Point2f, 3>& prev, const std::array<cv::Point2f, 3>& cur,
                                      double min_area_px) {
  if (!(triangle_area(prev[0], prev[1], prev[2]) >= min_area_px) ||
      !(triangle_area(cur[0], cur[1], cur[2]) >= min_area_px)) {
    return std::nullopt;
  }
  // Centre on the first point so the 6x6 system is well scaled in pixel units.
  const double ox = prev[0].x, oy = prev[0].y;
  Eigen::Matrix<double, 6, 6> A = Eigen::Matrix<double, 6, 6>::Zero();
  Eigen::Matrix<double, 6, 1> b;
  for (int k = 0; k < 3; ++k) {
    const double x = prev[k].x - ox, y = prev[k].y - oy;
    A(2 * k, 0) = x, A(2 * k, 1) = y, A(2 * k, 2) = 1;
    A(2 * k + 1, 3) = x, A(2 * k + 1, 4) = y, A(2 * k + 1, 5) = 1;
    b(2 * k) = cur[k].x, b(2 * k + 1) = cur[k].y;
  }
  const Eigen::FullPivLU<Eigen::Matrix<double, 6, 6>> lu(A);
  if (!lu.isInvertible()) return std::nullopt;
  const Eigen::Matrix<double, 6, 1> s = lu.solve(b);
  if (!s.allFinite()) return std::nullopt;
  // Undo the centring: x' = a0 (x - ox) + a1 (y - oy) + a2.
  const std::array<double, 6> a{s(0), s(1), s(2) - s(0) * ox - s(1) * oy,
                                s(3), s(4), s(5) - s(3) * ox - s(4) * oy};
  return detail::warp_from_params(WarpModelKind::Affine, a);
}

EgoMotion fit_three_best(const Correspondences& c, const ThreeBestConfig& cfg, cv::Size frame, double agree_px,
                         WarpModelKind model) {
  const int n = static_cast<int>(c.size());
  if (n < 3) return failed(fmt::format("{} matches, need 3", n), n);
  const int m = std::min(n, cfg.candidates);
  const double min_area = cfg.min_triangle_area * frame.area();
  // Triples in lexicographic order of (worst rank, middle, best): the first is the seed's best
  // three. Of the first cfg.triples well-spread ones the most supported wins (ties: the
  // earlier), so a wrong match among the best-ranked cannot decide the warp alone.
  std::optional<EgoMotion> best;
  std::vector<std::uint8_t> mask;
  int tried = 0;
  for (int k = 2; k < m && tried < cfg.triples; ++k) {
    for (int j = 1; j < k && tried < cfg.triples; ++j) {
      for (int i = 0; i < j && tried < cfg.triples; ++i) {
        auto w = affine_from_three({c.prev[i], c.prev[j], c.prev[k]}, {c.cur[i], c.cur[j], c.cur[k]}, min_area);
        if (!w) continue;
        ++tried;
        double ss = 0;
        const int agree = agreeing(c, *w, agree_px, mask, ss);
        if (best && agree <= best->inliers) continue;
        EgoMotion e;
        e.warp = *w;
        e.ok = true;
        e.matches = n;
        // The matches that agree with the triple are its support (the three themselves among
        // them), so the fit checks see how many correspondences back it, not just three.
        e.inliers = agree;
        e.rms = agree ? std::sqrt(ss / agree) : 0.0;
        e.confidence = static_cast<double>(agree) / n;
        best = e;
      }
    }
  }
  if (!best) return failed(fmt::format("no well-spread triple among the best {} of {} matches", m, n), n);
  if (cfg.refine) refine(c, agree_px, model, frame, *best);
  return *best;
}

FeatureConfig ThreeBestEstimator::descriptor_features(FeatureConfig f) {
  if (f.kind == FeatureKind::Klt) f.kind = FeatureKind::Orb;
  return f;
}

// No count check before the fit (0): fit_three_best needs 3 matches, not
// features.min_correspondences, and says so itself.
ThreeBestEstimator::ThreeBestEstimator(const EstimatorConfig& config)
    : CorrespondenceEstimator((validate(config), descriptor_features(config.features)), config.model, 0),
      config_(config) {
  if (config_.model != WarpModelKind::Affine && !config_.three_best.refine) {
    throw ConfigError(fmt::format("ego.model ({}) must be affine for the three-best estimator without "
                                  "ego.three_best.refine",
                                  to_string(config_.model)));
  }
}

}  // namespace egotrack
