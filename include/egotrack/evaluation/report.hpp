#pragma once
/// @file report.hpp
/// The method comparison behind `egotrack report`: run several ego-motion + detection
/// pipelines over sequences with ground truth, collect per-frame numbers (registration
/// error, particle count, wall time), score them with metrics.hpp, and draw the plots
/// (plot.hpp) and the Markdown page.

#include <cstdint>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <opencv2/core.hpp>

#include "egotrack/tracker.hpp"
#include "egotrack/evaluation/metrics.hpp"
#include "egotrack/io/dataset_layout.hpp"
#include "egotrack/io/frame_sequence.hpp"
#include "egotrack/io/ego_csv.hpp"
#include "egotrack/core/types.hpp"

namespace egotrack {

/// One pipeline the report compares: an ego-motion estimator, followed by the particle filter
/// (the Tracker) or by Thoduka et al.'s threshold detector (the Detector). Every estimator
/// can be run either way; a new estimator needs nothing here.
struct ReportMethod {
  EstimatorKind estimator = EstimatorKind::TwoPass;
  bool threshold = false;  ///< The threshold detector instead of the particle filter.

  friend bool operator==(const ReportMethod&, const ReportMethod&) = default;

  // The methods of the default report.
  static const ReportMethod TwoPassFilter, ThreeBestFilter, FourierMellinFilter, FourierMellinThreshold,
      RansacFilter;
};
inline constexpr ReportMethod ReportMethod::TwoPassFilter{EstimatorKind::TwoPass, false};
inline constexpr ReportMethod ReportMethod::ThreeBestFilter{EstimatorKind::ThreeBest, false};
inline constexpr ReportMethod ReportMethod::FourierMellinFilter{EstimatorKind::FourierMellin, false};
inline constexpr ReportMethod ReportMethod::FourierMellinThreshold{EstimatorKind::FourierMellin, true};
inline constexpr ReportMethod ReportMethod::RansacFilter{EstimatorKind::Ransac, false};

/// Command-line name: the estimator's name ("two-pass"), with "-threshold" for the threshold
/// detector ("ransac-threshold"; Fourier-Mellin's is "fm-threshold", Thoduka et al.'s
/// pipeline as they published it).
[[nodiscard]] std::string to_string(const ReportMethod& method);
/// Human label for tables and legends, e.g. "two-pass + PF", "Fourier-Mellin + threshold".
[[nodiscard]] std::string label(const ReportMethod& method);
/// Inverse of to_string; throws ConfigError naming the value and listing the valid names.
[[nodiscard]] ReportMethod parse_report_method(std::string_view name);
/// Parses "a,b,c" (empty items ignored, duplicates dropped, order kept); ConfigError when
/// a name is unknown or the list is empty.
[[nodiscard]] std::vector<ReportMethod> parse_report_methods(std::string_view list);
/// The default report's five methods: two-pass, three-best, Fourier-Mellin and RANSAC with the
/// particle filter, and Thoduka et al.'s Fourier-Mellin + threshold.
[[nodiscard]] std::vector<ReportMethod> all_report_methods();
/// Whether the method runs the particle filter and track manager (tracks with ids), as
/// opposed to untracked threshold detections.
[[nodiscard]] bool uses_particle_filter(const ReportMethod& method);

/// Where one sequence's frames and ground truth are.
struct ReportSequence {
  std::string name;                 ///< Folder name (made unique by the caller if needed).
  std::filesystem::path frames;     ///< Folder of frames.
  std::filesystem::path gt;         ///< Ground truth (a MOTChallenge file unless gt_format says).
  GroundTruthFormat gt_format = GroundTruthFormat::Mot;  ///< How `gt` is read (dataset_layout.hpp).
  std::filesystem::path ego_gt;     ///< True ego-motion CSV; empty when there is none.
};

/// Finds the frames and ground truth of `folder` by its layout (resolve_dataset): a MOTChallenge
/// sequence (seqinfo.ini, gt/gt.txt), KITTI's image_02/NNNN (label_02/NNNN.txt), DAVIS's
/// JPEGImages/480p/SEQ (Annotations/480p/SEQ), or frames in the folder, its img1/ or
/// JPEGImages/ with gt.txt beside them, in the folder or in gt/gt.txt; ego_gt.csv beside gt.txt.
/// nullopt when there is no ground truth. Throws InputError naming the folder when it does
/// not exist, holds no frames, or is a root of several sequences.
[[nodiscard]] std::optional<ReportSequence> locate_sequence(const std::filesystem::path& folder);

/// What the report runs and how.
struct ReportOptions {
  TrackerConfig tracker;           ///< Base config (detection.* for fm-threshold); ego.kind is set per method.
  EvaluationConfig evaluation;     ///< IoU 0.5, omega_b/omega_g 0.5 by default.
  FrameSequenceOptions frames;     ///< Stride etc.
  int grid_step = 8;               ///< Registration error grid spacing, pixels.
};

/// One processed frame of one method.
struct ReportFrame {
  int frame = 0;               ///< Frame::index.
  bool ego_ok = false;         ///< The estimator's ok flag (false on the first frame).
  double registration = -1.0;  ///< Mean grid error against the truth, px; -1 without truth / first frame.
  int particles = 0;           ///< Particle count after this frame (0 for fm-threshold).
  int boxes = 0;               ///< Boxes reported (confirmed tracks or detections).
  double ms = 0.0;             ///< Wall time of the pipeline for this frame (no I/O, no rendering).
};

/// Everything one method produced and scored on one sequence.
struct MethodResult {
  ReportMethod method = ReportMethod::TwoPassFilter;
  std::vector<ReportFrame> frames;      ///< Every processed frame, in order.
  std::vector<BoxRecord> boxes;         ///< Confirmed tracks (ids >= 0) or detections (id -1).
  std::vector<EgoCsvRow> ego;           ///< Estimated ego-motion of every frame but the first.
  EvaluationReport scores;              ///< evaluate() over the processed ground-truth frames.
  std::vector<int> scored_frames;       ///< The frames evaluate() was given (FrameSelection::List).
  std::optional<RegistrationScores> registration;  ///< When the sequence has ego_gt.csv.
  double seconds = 0.0;                 ///< Sum of ReportFrame::ms, seconds.
  double fps = 0.0;                     ///< Processed frames / seconds.
  int ego_failures = 0;                 ///< Frames whose estimate was not ok.
};

/// Called after each processed frame with (frames done, frames total).
using ReportProgress = std::function<void(int, int)>;

/// Runs `method` over `sequence` and scores it. Throws InputError for unreadable input
/// (naming the file) and ConfigError for bad options.
[[nodiscard]] MethodResult run_method(const ReportSequence& sequence, ReportMethod method,
                                      const ReportOptions& options, const ReportProgress& progress = {});

/// The true warps of a sequence, composed over the stride: entry for frame f maps the
/// previous processed frame to f (H products; model Homography unless stride is 1).
/// `frames` are the processed frame indices in order.
[[nodiscard]] std::vector<WarpSample> truth_over_frames(const std::vector<WarpSample>& truth,
                                                        const std::vector<int>& frames);

/// A fixed, distinguishable colour per method (BGR), the same in every plot.
[[nodiscard]] cv::Scalar method_color(const ReportMethod& method);

// --- The whole report ---------------------------------------------------------------------

/// One sequence's results, in method order.
struct SequenceReport {
  ReportSequence sequence;
  cv::Size frame_size;
  std::vector<MethodResult> methods;
};

/// Writes one method's outputs into `dir` (created): `tracks.txt` (MOTChallenge results;
/// for fm-threshold `boxes.txt`, ids -1) and `ego.csv`, so `egotrack eval` can rescore them.
void write_method_outputs(const MethodResult& result, const std::filesystem::path& dir);

/// Writes, into `outdir` (created): per sequence `<name>_registration.png` (one line per
/// estimator: the two Fourier-Mellin methods share theirs; only with a true
/// ego-motion), `<name>_particles.png`, `<name>_precision_recall.png`, and `report.md` with
/// the table (one row per sequence x method) and the plots. `command` is quoted on the page;
/// `skipped` lists inputs left out (with the reason). Throws InputError naming a file that
/// cannot be written.
void write_report(const std::vector<SequenceReport>& sequences, const std::filesystem::path& outdir,
                  const std::string& command, const std::vector<std::string>& skipped = {});

/// The Markdown table row of one method on one sequence (as in report.md).
[[nodiscard]] std::string table_row(const SequenceReport& sequence, const MethodResult& method);

}  // namespace egotrack
