#include "egotrack/registration/hybrid.hpp"

#include <algorithm>
#include <string>

#include <fmt/format.h>

#include "egotrack/core/warp.hpp"
#include "egotrack/registration/fourier_mellin.hpp"
#include "egotrack/registration/verification.hpp"
#include "registration/descriptor_candidate.hpp"
#include "registration/failed_motion.hpp"

namespace egotrack {
namespace {

FeatureConfig klt_config(const EstimatorConfig& c) {
  FeatureConfig f = c.features;
  f.kind = FeatureKind::Klt;
  return f;
}

FourierMellinConfig coarse_config(const EstimatorConfig& c) {
  FourierMellinConfig f = c.fourier_mellin;
  f.max_work_width = c.hybrid.coarse_width;
  // LK corrects the prediction; the patch refinement would only add cost.
  f.refine_passes = 0;
  return f;
}

}  // namespace

HybridEstimator::HybridEstimator(const EstimatorConfig& config)
    : config_((validate(config), config)),
      need_(std::max(config.features.min_correspondences, min_correspondences(config.model))),
      klt_(klt_config(config)),
      descriptor_(std::make_unique<DescriptorCandidate>(config)),
      coarse_(std::make_unique<FourierMellinEstimator>(coarse_config(config))),
      last_(Warp::identity(config.model)) {}

HybridEstimator::~HybridEstimator() = default;

void HybridEstimator::set_excluded_regions(std::span<const cv::Rect2d> regions_prev) {
  klt_.set_excluded_regions(regions_prev);
  descriptor_->set_excluded_regions(regions_prev);
}

EgoMotion HybridEstimator::fit(const Correspondences& c, cv::Size frame) {
  if (static_cast<int>(c.size()) < need_) {
    return failed_motion(config_.model,
                         fmt::format("{} correspondences ({} features), need {}", c.size(), c.features, need_),
                         static_cast<int>(c.size()));
  }
  EgoMotion e = config_.hybrid.fine == FineFit::Ransac
                    ? fit_ransac(c, config_.model, config_.ransac, frame, ransac_)
                    : fit_two_pass(c, config_.model, config_.two_pass, frame, two_pass_);
  e.features = c.features;
  return e;
}

EgoMotion HybridEstimator::estimate(const Frame& prev, const Frame& cur) {
  if (prev.empty() || cur.empty() || prev.size() != cur.size()) {
    EgoMotion e = failed_motion(config_.model, "frames empty or of different size", 0);
    e.estimator = std::string(name());
    return e;
  }
  const cv::Size frame = cur.size();
  std::string reasons;
  EgoMotion best;
  bool found = false;
  auto attempt = [&](std::string_view label, const Correspondences& c, bool tracked, const Warp* coarse) {
    EgoMotion e = fit(c, frame);
    const auto why = check_motion({&e, &c, tracked, coarse, &prev.gray, &cur.gray}, frame, config_.verify);
    if (!why) {
      best = std::move(e);
      found = true;
      return true;
    }
    reasons += fmt::format("{}{}: {}", reasons.empty() ? "" : "; ", label, *why);
    if (best.features == 0) best = std::move(e);  // the first candidate's counts are reported
    return false;
  };

  const bool have_last = last_index_ >= 0 && last_index_ == prev.index;
  const bool moved = have_last && mean_grid_error(last_, Warp::identity(last_.model), frame, 16) > 1.0;
  if (!config_.hybrid.always_coarse) {
    const Correspondences& c = klt_.find(prev, cur);
    if (!attempt("klt", c, true, nullptr) && moved) attempt("klt from the last motion", klt_.track_again(last_), true, nullptr);
  }
  if (!found) {
    const EgoMotion coarse = coarse_->estimate(prev, cur);
    if (coarse.ok) {
      const Correspondences& c = config_.hybrid.always_coarse ? klt_.find(prev, cur, coarse.warp) : klt_.track_again(coarse.warp);
      attempt("klt from fourier-mellin", c, true, &coarse.warp);
    } else {
      reasons += fmt::format("{}fourier-mellin: {}", reasons.empty() ? "" : "; ", coarse.message);
    }
  }
  if (!found && config_.hybrid.descriptor_fallback) {
    std::string why;
    if (auto e = descriptor_->estimate(prev, cur, why)) {
      best = std::move(*e);
      found = true;
    } else {
      reasons += fmt::format("{}orb + ransac: {}", reasons.empty() ? "" : "; ", why);
    }
  }
  if (found) {
    last_ = best.warp;
    last_index_ = cur.index;
  } else {
    last_index_ = -1;
    // EgoMotion's invariant: not ok carries the identity.
    const int features = best.features, matches = best.matches;
    best = failed_motion(config_.model, "no candidate passed the checks (" + reasons + ")", matches);
    best.features = features;
  }
  best.estimator = std::string(name());
  return best;
}

std::unique_ptr<EgoMotionEstimator> make_hybrid_estimator(const EstimatorConfig& config) {
  return std::make_unique<HybridEstimator>(config);
}

}  // namespace egotrack
