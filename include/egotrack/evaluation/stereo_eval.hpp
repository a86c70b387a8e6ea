#pragma once
/// @file evaluation/stereo_eval.hpp
/// Scores each stage of Min & Huang's stereo path on a sequence written by
/// `egotrack synth --scene 3d --stereo` against the ground truth there: the disparity
/// (disparity/), the mixed flow and the visual odometry (camera_gt.csv), the residual-flow
/// evidence (masks/), and the time of each stage. `egotrack stereo-eval` prints it.

#include <cstddef>
#include <filesystem>
#include <functional>
#include <vector>

#include "egotrack/core/statistics.hpp"
#include "egotrack/io/frame_sequence.hpp"
#include "egotrack/stereo/config.hpp"
#include "egotrack/stereo/disparity.hpp"
#include "egotrack/stereo/pipeline.hpp"

namespace egotrack {

/// Where the sequence is and how to run it.
struct StereoEvalInput {
  std::filesystem::path dir;    ///< The synth --stereo folder (left frames, masks/, disparity/, camera_gt.csv).
  std::filesystem::path right;  ///< Right frames; empty = dir/right.
  std::filesystem::path calib;  ///< Stereo calibration; empty = dir/calib.yaml.
  FrameSequenceOptions frames;  ///< Stride, first/last; read strictly.
  bool gt_disparity = false;    ///< Run on the true disparity instead of SGBM.
};

/// One frame's scores.
struct StereoFrameScore {
  int frame = 0;
  bool ok = false;  ///< The odometry's ok flag.
  int points = 0, inliers = 0;
  double disparity_mae = 0, flow_epe = 0;
  bool scored_motion = false;  ///< The remaining fields are set (ok, and not the first frame).
  StereoMotion motion, truth;
  double translation_error = 0, rotation_error_deg = 0, ego_flow_error = 0;
};

/// Every stage's scores over the sequence (per-frame samples; summarize() them).
struct StereoEvaluation {
  StereoCalib calib;
  int frames = 0;  ///< Pairs read.
  int steps = 0;   ///< Frames with a previous one (flow and odometry ran).
  int ok = 0;      ///< Steps whose odometry was ok.
  std::vector<double> disparity_mae, disparity_bad1, disparity_density;
  std::vector<double> flow_epe_mean, flow_epe_median;  ///< Background end-point error per frame, px.
  std::vector<double> translation_error;  ///< |dV| / |V| per ok step.
  std::vector<double> rotation_error;     ///< |dW| / |W| per ok step with a rotation of at least 0.1 degree.
  std::vector<double> rotation_error_deg; ///< |dW| in degrees per ok step.
  std::vector<double> ego_flow_error;     ///< Estimated vs true ego flow through the true depth, relative.
  std::vector<double> inlier_share;
  std::vector<double> evidence_objects, evidence_background;  ///< Mean evidence on / off the objects.
  std::vector<double> lit_objects, lit_background;            ///< Share with evidence > 0.
  StereoTimes times;                                         ///< Sums over the frames (disparity) / steps.
  std::vector<StereoFrameScore> per_frame;

  /// Share of the steps whose translation error is below 4 %.
  [[nodiscard]] double within_4pct() const;
  /// Mean milliseconds per frame of each stage and in total.
  [[nodiscard]] StereoTimes mean_times() const;
};

/// Called for every frame with its left image and the stereo path's result (e.g. to draw it).
using StereoFrameCallback = std::function<void(const Frame& left, const StereoResult& result)>;

/// Runs the stereo path over `input` and scores it. Throws InputError naming the file that is
/// missing or unreadable, ConfigError for a bad config.
[[nodiscard]] StereoEvaluation evaluate_stereo(const StereoEvalInput& input, const StereoConfig& config,
                                               const StereoFrameCallback& on_frame = {});

}  // namespace egotrack
