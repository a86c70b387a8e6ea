#include "egotrack/two_pass.hpp"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>

#include "egotrack/warp.hpp"

namespace egotrack {
namespace {

// Fit on the selected correspondences; H_cur_prev is left for the end (make_warp), so the
// passes do not pay for the homography of bilinear / pseudo-perspective warps.
std::optional<Warp> fit_selected(WarpModelKind model, const Correspondences& c, std::span<const std::uint8_t> use) {
  const std::span<const cv::Point2f> p(c.prev), q(c.cur);
  auto wrap = [&](auto params) -> std::optional<Warp> {
    if (!params) return std::nullopt;
    return detail::warp_from_params(model, *params);
  };
  switch (model) {
    case WarpModelKind::Similarity: return wrap(fit_params<SimilarityModel>(p, q, use));
    case WarpModelKind::Affine: return wrap(fit_params<AffineModel>(p, q, use));
    case WarpModelKind::Bilinear: return wrap(fit_params<BilinearModel>(p, q, use));
    case WarpModelKind::PseudoPerspective: return wrap(fit_params<PseudoPerspectiveModel>(p, q, use));
    case WarpModelKind::Homography: return fit_warp(model, p, q, use);
  }
  return std::nullopt;
}

double median_of(std::vector<double>& v) {
  const auto mid = v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2);
  std::nth_element(v.begin(), mid, v.end());
  return *mid;
}

EgoMotion failed(WarpModelKind model, std::string message, int matches) {
  EgoMotion e;
  e.warp = Warp::identity(model);
  e.ok = false;
  e.matches = matches;
  e.message = std::move(message);
  return e;
}

}  // namespace

EgoMotion fit_two_pass(const Correspondences& corr, WarpModelKind model, const TwoPassConfig& cfg, cv::Size frame) {
  TwoPassScratch scratch;
  return fit_two_pass(corr, model, cfg, frame, scratch);
}

EgoMotion fit_two_pass(const Correspondences& corr, WarpModelKind model, const TwoPassConfig& cfg, cv::Size frame,
                       TwoPassScratch& s) {
  const int n = static_cast<int>(corr.size());
  const int need = min_correspondences(model);
  if (n < need) {
    return failed(model, fmt::format("{} correspondences, the {} model needs {}", n, to_string(model), need), n);
  }
  s.use.assign(corr.size(), 1);
  s.next.resize(corr.size());
  s.residual.resize(corr.size());
  std::optional<Warp> w;
  auto fit_and_residuals = [&](int pass) {
    w = fit_selected(model, corr, s.use);
    if (!w) return false;
    for (int i = 0; i < n; ++i) {
      const cv::Point2d d = w->map(corr.prev[i]) - cv::Point2d(corr.cur[i]);
      s.residual[i] = std::hypot(d.x, d.y);
    }
    (void)pass;
    return true;
  };
  if (!fit_and_residuals(1)) return failed(model, fmt::format("degenerate {} fit on all correspondences", to_string(model)), n);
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
    if (!fit_and_residuals(0)) return failed(model, fmt::format("degenerate {} fit on the trimmed set", to_string(model)), n);
  }
  // Jung-Sukhatme's passes: threshold the residuals at epsilon, refit on the inliers, until
  // the inlier set stops changing.
  for (int pass = 1; pass < cfg.max_passes; ++pass) {
    double eps = cfg.epsilon;
    if (cfg.robust_epsilon) {
      s.sorted = s.residual;
      const double med = median_of(s.sorted);
      for (auto& r : s.sorted) r = std::abs(r - med);
      const double mad = median_of(s.sorted);
      eps = std::clamp(med + cfg.mad_factor * 1.4826 * mad, cfg.epsilon_min, cfg.epsilon);
    }
    int count = 0;
    for (int i = 0; i < n; ++i) count += (s.next[i] = s.residual[i] < eps ? 1 : 0);
    if (count < need) {
      return failed(model,
                    fmt::format("{} of {} correspondences within epsilon {:.2f} px, the {} model needs {}", count, n,
                                eps, to_string(model), need),
                    n);
    }
    if (s.next == s.use) break;
    std::swap(s.use, s.next);
    if (!fit_and_residuals(pass + 1)) {
      return failed(model, fmt::format("degenerate {} fit on pass {}", to_string(model), pass + 1), n);
    }
  }
  EgoMotion e;
  e.warp = (model == WarpModelKind::Bilinear || model == WarpModelKind::PseudoPerspective) && !frame.empty()
               ? make_warp(model, w->params, frame)
               : *w;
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

TwoPassEstimator::TwoPassEstimator(const EstimatorConfig& config)
    : config_((validate(config), config)), finder_(config.features) {}

EgoMotion TwoPassEstimator::estimate(const Frame& prev, const Frame& cur) {
  EgoMotion e;
  if (prev.empty() || cur.empty() || prev.size() != cur.size()) {
    e = failed(config_.model, "frames empty or of different size", 0);
  } else {
    const Correspondences& c = finder_.find(prev, cur);
    last_ = &c;
    const int need = std::max(config_.features.min_correspondences, min_correspondences(config_.model));
    if (static_cast<int>(c.size()) < need) {
      e = failed(config_.model, fmt::format("{} correspondences ({} features), need {}", c.size(), c.features, need),
                 static_cast<int>(c.size()));
    } else {
      e = fit_two_pass(c, config_.model, config_.two_pass, cur.size(), scratch_);
    }
    e.features = c.features;
  }
  e.estimator = std::string(name());
  return e;
}

}  // namespace egotrack
