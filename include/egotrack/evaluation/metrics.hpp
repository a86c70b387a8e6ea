#pragma once
/// @file metrics.hpp
/// Scores results against ground truth: precision/recall at an IoU threshold, Thoduka et al.'s
/// object-level TPR/FNR/FDR, CLEAR MOT (MOTA, MOTP, ID switches, fragmentations), IDF1,
/// the particle precision of the filter, and the registration error of an estimator.
///
/// Every definition, convention and corner case is written out in docs/evaluation.md;
/// the comments here say what each number is, that file says exactly how it is counted.
///
/// Conventions:
/// - boxes are `cv::Rect2d` (left, top, width, height) as in MOTChallenge files; the box
///   covers [left, left + width) x [top, top + height) (continuous area, no +1);
/// - denominators are clamped to at least 1 (TrackEval's convention): an empty ground truth
///   gives recall 0 and MOTA = -(fp + id switches); no detections give precision 0, FDR 0;
/// - only the frames selected by `EvaluationOptions::frames` count; by default the frames
///   that appear in the ground truth, so sparsely annotated sequences score correctly.

#include <span>
#include <vector>

#include <opencv2/core.hpp>

#include "egotrack/core/boxes.hpp"
#include "egotrack/evaluation/config.hpp"
#include "egotrack/core/types.hpp"

namespace egotrack {

/// Area of `region` covered by the union of `boxes` (exact, overlapping boxes counted once).
[[nodiscard]] double covered_area(const cv::Rect2d& region, std::span<const cv::Rect2d> boxes);

/// Area of the union of `boxes` (exact, overlapping boxes counted once).
[[nodiscard]] double union_area(std::span<const cv::Rect2d> boxes);

/// Which frames are scored.
enum class FrameSelection : std::uint8_t {
  GroundTruth,  ///< Frames with at least one ground-truth row (also ignore rows). Default.
  Union,        ///< Frames of the ground truth or the results.
  List,         ///< Exactly `EvaluationOptions::frame_list`.
};

/// What to score and how. Thresholds and classes are the shared EvaluationConfig
/// (validated by validate(const EvaluationConfig&)).
struct EvaluationOptions : EvaluationConfig {
  FrameSelection frames = FrameSelection::GroundTruth;
  std::vector<int> frame_list;  ///< Frames to score when `frames` is List.
};

/// Detection scores at an IoU threshold: per frame an optimal one-to-one matching of
/// ground truth to results (Hungarian, most matches first, then highest total IoU), where
/// a pair may match only when IoU >= iou; summed over the frames.
/// Invariants: tp + fn = gt, tp + fp = detections.
struct DetectionScores {
  int gt = 0;          ///< Considered ground-truth boxes.
  int detections = 0;  ///< Result boxes (after dropping those matched to ignore regions).
  int tp = 0, fp = 0, fn = 0;
  double precision = 0.0;  ///< tp / detections.
  double recall = 0.0;     ///< tp / gt.
  double f1 = 0.0;         ///< 2 tp / (gt + detections).
  double mean_iou = 0.0;   ///< Mean IoU of the matched pairs.
};

/// Thoduka et al.'s object-level scores (their section 4 and Eq. 5), summed over frames.
/// Per frame, each result box is attributed to the considered GT box it overlaps most (by
/// area). For a GT box g with D the result boxes attributed to it: TP when
/// |g ∩ ∪D| > omega_b |∪D| and |g ∩ ∪D| > omega_g |g| (several detections count together);
/// FN when no result box overlaps g at all; otherwise partial (neither). FP is a result box
/// that overlaps no GT box at all. n_tp + n_fn + n_partial = n_gt.
struct ObjectScores {
  int n_gt = 0;          ///< Considered GT boxes.
  int n_detections = 0;  ///< Result boxes, without those that overlap only ignore regions.
  int n_tp = 0, n_fn = 0, n_fp = 0;
  int n_partial = 0;     ///< GT boxes overlapped, but not enough to be TP.
  double tpr = 0.0;      ///< n_tp / n_gt.
  double fnr = 0.0;      ///< n_fn / n_gt.
  double fdr = 0.0;      ///< n_fp / n_detections.
};

/// CLEAR MOT (Bernardin & Stiefelhagen 2008) and identity scores (Ristani et al. 2016).
/// Only computed when every result row carries an id >= 0 (`computed`).
struct MotScores {
  bool computed = false;   ///< False for untracked detections (id -1): the rest is zero.
  int gt = 0;              ///< Considered GT boxes over the frames.
  int detections = 0;      ///< Result boxes (after dropping those matched to ignore regions).
  int matches = 0, fp = 0, fn = 0;
  int id_switches = 0;     ///< A GT matched to another id than at its previous match.
  int fragmentations = 0;  ///< Times a GT's tracking resumes after an interruption.
  int gt_ids = 0, track_ids = 0;
  int mostly_tracked = 0, partially_tracked = 0, mostly_lost = 0;  ///< >= 80 %, else, < 20 %.
  double mota = 0.0;       ///< 1 - (fn + fp + id_switches) / gt; may be negative.
  double motp = 0.0;       ///< Mean IoU of the matches (higher is better, TrackEval's sense).
  int idtp = 0, idfp = 0, idfn = 0;
  double idf1 = 0.0;       ///< 2 idtp / (2 idtp + idfp + idfn).
  double idp = 0.0;        ///< idtp / (idtp + idfp).
  double idr = 0.0;        ///< idtp / (idtp + idfn).
};

/// The counts of one scored frame (detection matching; switches when MOT is computed).
struct FrameScores {
  int frame = 0;
  int gt = 0, detections = 0, tp = 0, fp = 0, fn = 0;
  int id_switches = 0;
};

/// Everything evaluate() measures.
struct EvaluationReport {
  DetectionScores detection;
  ObjectScores objects;
  MotScores mot;
  std::vector<FrameScores> per_frame;  ///< One per scored frame, in frame order.
  int frames = 0;              ///< Frames scored.
  int ignored_gt = 0;          ///< GT rows in scored frames that are ignore regions.
  int ignored_results = 0;     ///< Result rows dropped because they match an ignore region.
  int results_outside = 0;     ///< Result rows in frames that are not scored.
};

/// Scores `results` against `gt` over the frames `options` selects.
/// GT rows with confidence 0 or a class outside `options.classes` are ignore regions: not
/// counted, and results matched to them (IoU >= iou, Hungarian over all GT) are dropped.
/// Throws ConfigError for bad options and InputError when an id appears twice in one
/// frame (of the considered GT, or of tracked results).
[[nodiscard]] EvaluationReport evaluate(const std::vector<BoxRecord>& gt, const std::vector<BoxRecord>& results,
                                        const EvaluationOptions& options = {});

/// Share of the particles' total weight that lies inside at least one of `gt_boxes`
/// (the filter's particle precision). Weights need not be normalised; 0 when the total
/// weight is 0 or there are no particles.
[[nodiscard]] double weight_inside(std::span<const Particle> particles, const std::vector<cv::Rect2d>& gt_boxes);

/// One frame's warp, as a ground-truth or estimated ego-motion file holds it.
struct WarpSample {
  int frame = 0;    ///< The current frame of the pair (prev -> cur).
  Warp warp;        ///< H_cur_prev as the file gives it.
  bool ok = true;   ///< Whether the estimator trusted it (ground truth: always true).
};

/// Registration error of one frame: |W_est(p) - W_gt(p)| over a grid of points p.
struct FrameRegistrationError {
  int frame = 0;
  bool ok = true;      ///< The estimator's own ok flag.
  double mean = 0.0;    ///< Mean over the grid points, pixels.
  double median = 0.0;  ///< Median over the grid points, pixels.
  double max = 0.0;     ///< Largest over the grid points, pixels.
};

/// Registration error over a sequence.
struct RegistrationScores {
  int frames = 0;          ///< Frames present in both files (scored).
  int missing = 0;         ///< Ground-truth frames without an estimate.
  int not_ok = 0;          ///< Scored frames the estimator flagged as not ok.
  double mean = 0.0;       ///< Mean over frames of the per-frame mean.
  double median = 0.0;     ///< Median over frames of the per-frame mean.
  double max = 0.0;        ///< Largest per-frame max.
  std::vector<FrameRegistrationError> per_frame;  ///< Sorted by frame.
};

/// Compares estimated warps to true ones on the grid p = (i step, j step) inside an image of
/// `size` (warp.hpp's mean_grid_error grid). Frames are paired by number; frames flagged not
/// ok are scored too (the pipeline then uses the identity), and counted in `not_ok`.
/// Throws ConfigError when `size` is empty or `step` < 1.
[[nodiscard]] RegistrationScores registration_error(std::span<const WarpSample> truth,
                                                    std::span<const WarpSample> estimate, cv::Size size,
                                                    int step = 8);

}  // namespace egotrack
