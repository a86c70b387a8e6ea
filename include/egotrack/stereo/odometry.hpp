#pragma once
/// @file odometry.hpp
/// Min & Huang's visual odometry (their 2.4): the camera's six motion parameters (V, W) by linear
/// least squares of the flow-depth-motion relation (Eq. 7) over Harris corners with stereo depth,
/// made robust to corners on moving objects by RANSAC over 3-point samples.
///
/// Frames and signs. Everything is computed in the *current* left frame: corners, their depth (from
/// the current pair's disparity) and the backward flow `flow_cur_prev` (where each pixel of the
/// current frame was in the previous one). The rigid motion found maps a point from the current
/// camera frame to the previous one, X_prev = R_prev_cur X_cur + t_prev_cur. Min & Huang's
/// parameters of the camera's motion from prev to cur are then
///   V = t_prev_cur            (the camera's displacement, metres per frame, prev camera axes),
///   W = rotation vector of R_prev_cur   (radians per frame),
/// the signs of Eq. 1 (dP/dt = -(V + W x P) for a static point P in camera coordinates).
/// Camera axes: x right, y down, z forward.

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "egotrack/core/camera.hpp"
#include "egotrack/stereo/config.hpp"

namespace egotrack {

/// The camera's motion between two consecutive left frames.
///
/// Invariant: when `ok` is false, V and W are 0, R_prev_cur is the identity and `message`
/// says why.
struct StereoMotion {
  bool ok = false;
  std::string message;
  cv::Vec3d V{0, 0, 0};                        ///< Min & Huang's translation, metres per frame.
  cv::Vec3d W{0, 0, 0};                        ///< Min & Huang's rotation, radians per frame.
  cv::Matx33d R_prev_cur = cv::Matx33d::eye();  ///< X_prev = R_prev_cur X_cur + t_prev_cur.
  cv::Vec3d t_prev_cur{0, 0, 0};               ///< Equals V.
  int corners = 0;   ///< Harris corners detected in the current frame.
  int points = 0;    ///< Corners with valid depth and flow (the equations' points).
  int inliers = 0;   ///< Points the final fit used.
  double rms = 0.0;  ///< Flow residual RMS over the inliers, pixels.
};

/// The motion of a camera from pose `prev` to pose `cur` in this file's convention (for
/// ground truth: the poses of read_camera_gt_csv, io/ground_truth.hpp). ok = true.
[[nodiscard]] StereoMotion motion_between(const CameraPose& prev, const CameraPose& cur);

/// How far an estimate is from the truth, Min & Huang's way (parameters against the INS): the
/// translation error relative to the true translation, and the rotation error absolute and
/// relative to the true rotation.
struct MotionError {
  double translation = 0.0;   ///< |V - V_true| / |V_true| (0 when both are 0).
  double rotation_deg = 0.0;  ///< |W - W_true|, degrees per frame.
  double rotation = 0.0;      ///< |W - W_true| / |W_true| (0 when both are 0).
};
[[nodiscard]] MotionError motion_error(const StereoMotion& estimate, const StereoMotion& truth);

/// One correspondence of the least-squares system: a pixel of the current frame, where it was
/// in the previous frame, and its depth in the current camera frame (metres, > 0).
struct FlowPoint {
  cv::Point2d cur;
  cv::Point2d prev;
  double depth = 0.0;
};

/// Min & Huang Eq. 13: the least-squares (V, W) of Eq. 7 over `points` (all of them, or the
/// indices in `subset`), returned as the rigid motion's (t_prev_cur, omega) = (V, W).
/// `discrete` = true uses the matched position x' in the depth-change terms (first order in
/// rotation, exact in translation: u (Z + dZ) = f dX - x dZ rearranged); false is the literal
/// instantaneous Eq. 7. Returns std::nullopt when the system is singular (fewer than 3 points
/// or degenerate geometry).
[[nodiscard]] std::optional<cv::Vec6d> solve_eq7(const std::vector<FlowPoint>& points, const cv::Matx33d& K,
                                                 bool discrete, const std::vector<int>* subset = nullptr);

/// Min & Huang's visual odometer with RANSAC and an optional exact refinement.
///
/// Per call: Harris corners (goodFeaturesToTrack, useHarris) where the disparity is valid,
/// optionally only those on the ground plane (Eq. 8); depth Z = f B / d; RANSAC over 3-point
/// samples of solve_eq7; least squares on the inliers (twice, re-selecting inliers); then, when
/// config.vo_refine, cv::solvePnPRefineLM of the rigid motion on the inliers. Buffers are
/// reused across calls.
class StereoOdometry {
 public:
  /// Validates the config (ConfigError naming the stereo.* key).
  StereoOdometry(const StereoConfig& config, const StereoCalib& calib);
  ~StereoOdometry();
  StereoOdometry(StereoOdometry&&) noexcept;
  StereoOdometry& operator=(StereoOdometry&&) noexcept;

  /// Estimates the motion from the previous frame to `cur_gray`'s.
  /// Preconditions: `cur_gray` CV_8UC1, `disparity_cur` CV_32F (0 = invalid) and `flow_cur_prev`
  /// CV_32FC2 of one size (else InputError). A failure (too few points) is ok = false.
  const StereoMotion& estimate(const cv::Mat& cur_gray, const cv::Mat& disparity_cur, const cv::Mat& flow_cur_prev);

  /// As estimate(), but the corners are tracked from `cur_gray` into `prev_gray` by pyramidal
  /// Lucas-Kanade (config.vo_klt_window, vo_klt_levels) with a forward-backward check
  /// (vo_max_fb_error) instead of sampling a dense flow. Each frame's pyramid is built once:
  /// the current one is kept and reused when the next call's `prev_gray` is this frame.
  /// Preconditions: both frames CV_8UC1 and `disparity_cur` CV_32F of one size (else InputError).
  const StereoMotion& estimate_tracked(const cv::Mat& cur_gray, const cv::Mat& disparity_cur, const cv::Mat& prev_gray);

  /// The points of the last call and whether each was an inlier (diagnostics, drawing).
  [[nodiscard]] const std::vector<FlowPoint>& points() const;
  [[nodiscard]] const std::vector<std::uint8_t>& inliers() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace egotrack
