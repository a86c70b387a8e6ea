#include "egotrack/registration/two_pass.hpp"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>

#include "egotrack/core/statistics.hpp"
#include "egotrack/core/warp.hpp"
#include "core/warp_detail.hpp"
#include "egotrack/registration/ransac.hpp"
#include "registration/failed_motion.hpp"

namespace egotrack {
namespace {

// The first fit's set: RANSAC's consensus (when consensus_threshold > 0 and it holds enough
// points for the model; returns true), else all correspondences (false).
bool start_set(const Correspondences& corr, WarpModelKind model, const TwoPassConfig& cfg, cv::Size frame,
               TwoPassScratch& s) {
  const auto n = corr.size();
  s.use.assign(n, 1);
  if (cfg.consensus_threshold <= 0) return false;
  RansacConfig rc;
  rc.threshold = cfg.consensus_threshold;
  if (!fit_ransac(corr, model, rc, frame, s.ransac).ok) return false;
  const auto* m = s.ransac.inlier_mask.ptr<std::uint8_t>();
  if (std::count_if(m, m + n, [](std::uint8_t v) { return v != 0; }) < min_correspondences(model)) return false;
  for (std::size_t i = 0; i < n; ++i) s.use[i] = m[i] ? 1 : 0;
  return true;
}

// Correspondences within `threshold` px of e's warp.
int support(const EgoMotion& e, const Correspondences& corr, double threshold) {
  int k = 0;
  for (std::size_t i = 0; i < corr.size(); ++i) {
    const cv::Point2d d = e.warp.map(corr.prev[i]) - cv::Point2d(corr.cur[i]);
    k += d.x * d.x + d.y * d.y < threshold * threshold ? 1 : 0;
  }
  return k;
}

// Torr and Zisserman's MSAC cost of e's warp: sum over the correspondences of min(r^2, t^2).
double msac(const EgoMotion& e, const Correspondences& corr, double threshold) {
  double cost = 0;
  for (std::size_t i = 0; i < corr.size(); ++i) {
    const cv::Point2d d = e.warp.map(corr.prev[i]) - cv::Point2d(corr.cur[i]);
    cost += std::min(d.x * d.x + d.y * d.y, threshold * threshold);
  }
  return cost;
}

// The passes, common to all models. `refit()` fits on s.use and fills s.residual (pixels),
// returning false for a degenerate fit; s.use holds the start set (start_set). Returns the
// failure message, or nullopt with the last fit's inlier set in s.use and its residuals in
// s.residual.
template <class Refit>
std::optional<std::string> iterate(int n, WarpModelKind model, const TwoPassConfig& cfg, TwoPassScratch& s,
                                   Refit&& refit) {
  const int need = min_correspondences(model);
  s.next.resize(static_cast<std::size_t>(n));
  s.residual.resize(static_cast<std::size_t>(n));
  if (!refit()) return fmt::format("degenerate {} fit on the start set", to_string(model));
  // Concentration passes (as in FAST-LTS): refit on the share `trim` with the smallest
  // residuals until that subset repeats. T0 on all points is pulled towards slowly moving
  // objects; thresholding its residuals directly can lock onto that compromise (measured on
  // forward motion: 1 px error where the trimmed start gives 0.02 px, docs/registration.md).
  const int keep = std::max(need, static_cast<int>(std::ceil(cfg.trim * n)));
  for (int c = 0; c < cfg.trim_passes && keep < n; ++c) {
    s.sorted = s.residual;
    std::nth_element(s.sorted.begin(), s.sorted.begin() + (keep - 1), s.sorted.end());
    const double cut = s.sorted[static_cast<std::size_t>(keep - 1)];
    for (int i = 0; i < n; ++i) s.next[i] = s.residual[i] <= cut ? 1 : 0;
    if (s.next == s.use) break;
    std::swap(s.use, s.next);
    if (!refit()) return fmt::format("degenerate {} fit on the trimmed set", to_string(model));
  }
  // Jung-Sukhatme's passes: threshold the residuals at epsilon, refit on the inliers, until
  // the inlier set stops changing.
  for (int pass = 1; pass < cfg.max_passes; ++pass) {
    double eps = cfg.epsilon;
    if (cfg.robust_epsilon) {
      s.sorted = s.residual;
      const double med = upper_median(s.sorted);
      for (auto& r : s.sorted) r = std::abs(r - med);
      const double mad = upper_median(s.sorted);
      eps = std::clamp(med + cfg.mad_factor * 1.4826 * mad, cfg.epsilon_min, cfg.epsilon);
    }
    int count = 0;
    for (int i = 0; i < n; ++i) count += (s.next[i] = s.residual[i] < eps ? 1 : 0);
    if (count < need) {
      return fmt::format("{} of {} correspondences within epsilon {:.2f} px, the {} model needs {}", count, n, eps,
                         to_string(model), need);
    }
    if (s.next == s.use) break;
    std::swap(s.use, s.next);
    if (!refit()) return fmt::format("degenerate {} fit on pass {}", to_string(model), pass + 1);
  }
  return std::nullopt;
}

EgoMotion succeeded(const Warp& w, int n, const TwoPassScratch& s) {
  EgoMotion e;
  e.warp = w;
  e.ok = true;
  e.matches = n;
  double ss = 0;
  int m = 0;
  for (int i = 0; i < n; ++i) {
    if (!s.use[i]) continue;
    ss += s.residual[i] * s.residual[i];
    ++m;
  }
  e.inliers = m;
  e.rms = m ? std::sqrt(ss / m) : 0.0;
  e.confidence = n ? static_cast<double>(m) / n : 0.0;
  return e;
}

// The linear models: every pass runs on the correspondences normalised once, in fixed-size
// types, and only the final params go back to pixels. Why: renormalising, converting back
// and mapping through Warp::map per pass (with std::hypot for the residuals) was 60 % of
// the fit (perf on bench_registration Fit/two-pass/affine); the least-squares solution
// does not depend on the normalisation, so the result is the same up to rounding.
template <LinearWarpModel M>
EgoMotion fit_linear(const Correspondences& corr, const TwoPassConfig& cfg, cv::Size frame, TwoPassScratch& s) {
  const int n = static_cast<int>(corr.size());
  const bool normalised = s.points.set(corr.prev, corr.cur);
  std::array<double, M::num_params> an{};
  auto refit = [&] {
    if (!normalised) return false;
    const auto a = s.points.template fit<M>(s.use);
    if (!a) return false;
    an = *a;
    s.points.template residuals<M>(an, s.residual);
    return true;
  };
  if (auto error = iterate(n, M::kind, cfg, s, refit)) return failed_motion(M::kind, std::move(*error), n);
  const auto a = s.points.template to_pixels<M>(an);
  if (!a) return failed_motion(M::kind, fmt::format("degenerate {} fit", to_string(M::kind)), n);
  // H_cur_prev of bilinear / pseudo-perspective warps only once, at the end.
  constexpr bool approximate_h = M::kind == WarpModelKind::Bilinear || M::kind == WarpModelKind::PseudoPerspective;
  return succeeded(approximate_h && !frame.empty() ? make_warp(M::kind, *a, frame) : detail::warp_from_params(M::kind, *a),
                   n, s);
}

// The homography the same way: normalised once, every pass fitted and judged there.
EgoMotion fit_homography(const Correspondences& corr, const TwoPassConfig& cfg, TwoPassScratch& s) {
  const int n = static_cast<int>(corr.size());
  const bool normalised = s.points.set(corr.prev, corr.cur);
  cv::Matx33d H_n;
  auto refit = [&] {
    if (!normalised) return false;
    const auto h = s.points.fit_homography(s.use);
    if (!h) return false;
    H_n = *h;
    s.points.homography_residuals(H_n, s.residual);
    return true;
  };
  if (auto error = iterate(n, WarpModelKind::Homography, cfg, s, refit)) {
    return failed_motion(WarpModelKind::Homography, std::move(*error), n);
  }
  const auto h = s.points.homography_to_pixels(H_n);
  if (!h) return failed_motion(WarpModelKind::Homography, "degenerate homography fit", n);
  const std::array<double, 8> a{(*h)(0, 0), (*h)(0, 1), (*h)(0, 2), (*h)(1, 0), (*h)(1, 1), (*h)(1, 2), (*h)(2, 0), (*h)(2, 1)};
  return succeeded(detail::warp_from_params(WarpModelKind::Homography, a), n, s);
}

}  // namespace

EgoMotion fit_two_pass(const Correspondences& corr, WarpModelKind model, const TwoPassConfig& cfg, cv::Size frame,
                       TwoPassScratch& s) {
  const int n = static_cast<int>(corr.size());
  const int need = min_correspondences(model);
  if (n < need) {
    return failed_motion(model, fmt::format("{} correspondences, the {} model needs {}", n, to_string(model), need), n);
  }
  auto passes = [&] {
    switch (model) {
      case WarpModelKind::Similarity: return fit_linear<SimilarityModel>(corr, cfg, frame, s);
      case WarpModelKind::Affine: return fit_linear<AffineModel>(corr, cfg, frame, s);
      case WarpModelKind::Bilinear: return fit_linear<BilinearModel>(corr, cfg, frame, s);
      case WarpModelKind::PseudoPerspective: return fit_linear<PseudoPerspectiveModel>(corr, cfg, frame, s);
      case WarpModelKind::Homography: return fit_homography(corr, cfg, s);
    }
    return failed_motion(model, "unknown model", n);
  };
  if (!start_set(corr, model, cfg, frame, s)) return passes();
  EgoMotion from_consensus = passes();
  // Also from T0 on all: where RANSAC's best sample lies on a large object the T0 start can
  // still find the background. Keep the run more correspondences agree with, T0's on a tie,
  // both counted at one threshold scaled to the noise the consensus run measured (3 x its
  // inliers' rms, within [epsilon_min, epsilon]): each run's own inlier count has its own
  // threshold, and a compromise between two motions earns a loose one. Where the two warps
  // differ by more than that threshold, the MSAC cost can overrule the count (keep_consensus_run).
  s.use.assign(corr.size(), 1);
  EgoMotion from_all = passes();
  if (!from_consensus.ok) return from_all;
  if (!from_all.ok) return from_consensus;
  return keep_consensus_run(from_consensus, from_all, corr, cfg, frame) ? from_consensus : from_all;
}

bool keep_consensus_run(const EgoMotion& from_consensus, const EgoMotion& from_all, const Correspondences& corr,
                        const TwoPassConfig& cfg, cv::Size frame) {
  const double t = std::clamp(3.0 * from_consensus.rms, cfg.epsilon_min, cfg.epsilon);
  const bool by_count = support(from_consensus, corr, t) > support(from_all, corr, t);
  const bool by_cost = msac(from_consensus, corr, t) < msac(from_all, corr, t);
  if (by_count == by_cost) return by_count;
  // They differ: the cost decides only when the choice moves the registration by more than
  // the noise the threshold stands for. Below it the two warps are the same registration
  // within that noise, and keeping the count's choice leaves ordinary footage where it was.
  if (frame.empty()) {
    for (const auto& p : corr.prev) {
      frame.width = std::max(frame.width, static_cast<int>(p.x) + 1);
      frame.height = std::max(frame.height, static_cast<int>(p.y) + 1);
    }
  }
  return mean_grid_error(from_consensus.warp, from_all.warp, frame) > cfg.cost_gate * t ? by_cost : by_count;
}

EgoMotion fit_two_pass(const Correspondences& corr, WarpModelKind model, const TwoPassConfig& cfg, cv::Size frame) {
  TwoPassScratch scratch;
  return fit_two_pass(corr, model, cfg, frame, scratch);
}

}  // namespace egotrack
