#pragma once
/// @file evidence/background_evidence.hpp
/// The compensated background model (after fastMCD, Yi, Yun, Kim, Choi & Oh, CVPRW 2013; our
/// own code): the current frame against a per-cell model of what was seen there before,
/// warped onto each frame by its ego-motion, instead of against the previous frame alone. A
/// body that moves as one piece differs from that background over its whole surface as long
/// as it differs from what was there before; the frame difference lights only its edges.

#include <memory>
#include <string_view>

#include "egotrack/core/types.hpp"
#include "egotrack/evidence/config.hpp"
#include "egotrack/evidence/evidence_model.hpp"

namespace egotrack {

/// The "background" evidence model. Per cell of `cell` x `cell` pixels two single Gaussians
/// of the grey level (apparent and candidate: mean, variance, age). Per frame pair:
/// 1. the model (defined on the previous frame) is warped onto the current one with the
///    ego-motion, any warp model: every cell mixes the cells its centre lands between
///    (bilinear weights; mean, second moment and age mixed, so the variance grows where
///    different cells meet); cells whose source lies outside the previous frame start fresh;
/// 2. evidence of a pixel: z = |I - mean| / std of the apparent model (bilinear between cell
///    centres), e = z - detect_sigma, evidence = e / (e + scale) where e > 0, the apparent
///    model is at least min_age old and the pixel lies in R (compensation.margin); else 0;
/// 3. each cell's mean M of the current frame updates the apparent model when within
///    match_sigma of it, else the candidate (which restarts at M when it does not match
///    either); the update weighs the model by its age, capped at max_age, and the variance
///    by the cell's largest squared deviation (fastMCD's robustness to misregistration
///    inside a cell); a candidate older than the apparent model replaces it.
/// An untrusted ego-motion (ego.ok false) or a prev that is not the last call's cur restarts
/// the model from prev. Every buffer is reused once the size is fixed.
class BackgroundEvidence final : public EvidenceModel {
 public:
  /// Throws ConfigError for a bad config (`compensation` gives margin and keep_raw_diff).
  explicit BackgroundEvidence(const BackgroundEvidenceConfig& config = {}, const CompensationConfig& compensation = {});
  ~BackgroundEvidence() override;
  BackgroundEvidence(BackgroundEvidence&&) noexcept;
  BackgroundEvidence& operator=(BackgroundEvidence&&) noexcept;
  BackgroundEvidence(const BackgroundEvidence&) = delete;
  BackgroundEvidence& operator=(const BackgroundEvidence&) = delete;

  const MotionEvidence& compute(const Frame& prev, const Frame& cur, const EgoMotion& ego) override;
  void reset() override;
  [[nodiscard]] std::string_view name() const override { return "background"; }

  /// The apparent model's mean after the last call, CV_32F, one value per cell, grey levels
  /// (valid until the next call of this or background_age()).
  [[nodiscard]] const cv::Mat& background_mean() const;
  /// The apparent model's age after the last call, CV_32F, one value per cell, frames (valid
  /// until the next call of this or background_mean()).
  [[nodiscard]] const cv::Mat& background_age() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace egotrack
