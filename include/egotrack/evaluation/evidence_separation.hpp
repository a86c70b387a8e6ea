#pragma once
/// @file evaluation/evidence_separation.hpp
/// How well a motion evidence separates moving objects from the static scene, measured per
/// pixel against object masks (synth's masks/, DAVIS annotations): the evidence's own quality,
/// apart from what the filter, the clusters and the tracks make of it. The fast check of an
/// evidence model (track F1 is the slow one). Definitions: docs/evaluation.md.

#include <array>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "egotrack/core/types.hpp"

namespace egotrack {

/// The scores of an evidence over the frames added so far (all pixels pooled).
struct EvidenceSeparationReport {
  int frames = 0;                  ///< Frames scored (evidence and mask).
  long long object_pixels = 0;     ///< Valid pixels on objects.
  long long background_pixels = 0; ///< Valid pixels off objects, outside the band around them.
  /// ROC AUC: the probability that an object pixel's evidence exceeds a background pixel's
  /// (ties count half). 0.5 = no separation.
  double auc = 0.5;
  double background_p95 = 0.0, background_p99 = 0.0;  ///< The background's percentiles.
  double above_p95 = 0.0, above_p99 = 0.0;  ///< Share of object pixels above those percentiles.
  double mean_object = 0.0, mean_background = 0.0;  ///< Mean evidence.
  /// Objects (ground-truth boxes with enough mask pixels inside) whose median evidence exceeds
  /// the background's 99th percentile, i.e. more than half of whose pixels stand out, and all
  /// of them (0 without boxes).
  int objects_lit = 0, objects = 0;
};

/// Accumulates evidence values on and off object masks, frame by frame. Values are binned
/// (0 exactly in a bin of its own, then 1023 equal bins up to 1), so percentiles and AUC are
/// exact to 1/1023 of the evidence range.
class EvidenceSeparation {
 public:
  /// `band`: pixels within this distance (Chebyshev) of an object but not on it are left out
  /// of the background (flow spreads over an object's edge; they are neither side).
  /// `min_object_pixels`: boxes with fewer mask pixels inside are not counted as objects.
  explicit EvidenceSeparation(int band = 2, int min_object_pixels = 20);

  /// Adds one frame: `evidence.diff` where `evidence.valid`, against `object_mask` (CV_8U,
  /// non-zero on objects, the evidence's size). `objects`: the frame's considered
  /// ground-truth boxes, for the per-object count (may be empty). Throws
  /// std::invalid_argument when the mask's size or type does not fit.
  void add(const MotionEvidence& evidence, const cv::Mat& object_mask, std::span<const cv::Rect2d> objects = {});

  [[nodiscard]] EvidenceSeparationReport report() const;

  static constexpr int kBins = 1024;

 private:
  using Histogram = std::array<std::uint32_t, kBins>;
  int band_, min_object_pixels_;
  int frames_ = 0;
  std::vector<std::uint64_t> object_, background_;
  double sum_object_ = 0.0, sum_background_ = 0.0;
  std::vector<Histogram> per_object_;  // one histogram per counted object box
  cv::Mat near_, kernel_;              // scratch: the dilated mask
};

/// The report as one JSON object (text).
[[nodiscard]] std::string evidence_separation_json(const EvidenceSeparationReport& report);

}  // namespace egotrack
