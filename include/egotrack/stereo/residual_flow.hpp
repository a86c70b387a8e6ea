#pragma once
/// @file residual_flow.hpp
/// Min & Huang's stereo residual flow, the motion cue: the mixed flow measured between consecutive
/// left frames, the ego-motion flow that the camera's motion (V, W) predicts at every pixel with
/// depth (Eq. 7, evaluated exactly), and their difference, the residual (independent) flow of
/// Eq. 14. Its magnitude becomes a MotionEvidence, so the particle filter, clusters and tracks run
/// on it unchanged; Min & Huang's own segmentation (Otsu threshold, connected components, size
/// filter) turns it into boxes.
///
/// All maps live in the current left frame. Flows are CV_32FC2 (dx, dy) and point from the
/// current frame to the previous one: pixel x of the current frame was at x + flow(x).

#include <memory>
#include <vector>

#include <opencv2/core.hpp>

#include "egotrack/core/camera.hpp"
#include "egotrack/stereo/config.hpp"
#include "egotrack/stereo/odometry.hpp"
#include "egotrack/core/types.hpp"

namespace egotrack {

/// Dense optical flow between two grey frames (cv::DISOpticalFlow or Farneback).
class MixedFlow {
 public:
  /// Validates the config (ConfigError naming the stereo.* key).
  explicit MixedFlow(const StereoConfig& config = {});
  ~MixedFlow();
  MixedFlow(MixedFlow&&) noexcept;
  MixedFlow& operator=(MixedFlow&&) noexcept;

  /// Flow from `cur` to `prev` (CV_32FC2, pixel x of cur was at x + flow(x) in prev); valid
  /// until the next call. Preconditions: both CV_8UC1 of one size (else InputError).
  const cv::Mat& compute(const cv::Mat& cur, const cv::Mat& prev);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// The ego-motion flow at every pixel of the current frame: where the static point seen at
/// pixel x (depth f B / disparity(x)) was in the previous frame, minus x, under the rigid
/// motion of `motion` (X_prev = R_prev_cur X_cur + t_prev_cur).
/// `ego_flow` becomes CV_32FC2 (reusing its buffer); `valid` (CV_8U) is 255 where the
/// disparity is valid and the point projects in front of the previous camera. Preconditions:
/// `disparity` CV_32F (0 = invalid).
void predict_ego_flow(const StereoMotion& motion, const StereoCalib& calib, const cv::Mat& disparity, cv::Mat& ego_flow,
                      cv::Mat& valid);

/// Turns mixed and ego flow into the residual flow and a MotionEvidence.
///
/// residual = mixed - ego (Eq. 14), r = |residual|. With config.residual_normalize, r is divided
/// by its predicted standard deviation sigma(x) = sqrt(flow_sigma^2 + |g(x)|^2 disparity_sigma^2)
/// where g = d(ego flow)/d(disparity) is the translation part of the ego flow per pixel of
/// disparity (so depth noise, which grows with forward speed and distance from the focus of
/// expansion, does not light up the background). Evidence I_d = clamp((r - residual_floor) /
/// residual_scale, 0, 1) where it is measured (valid ego flow, texture, mixed flow landing inside
/// the previous frame, margin from the border: measured()), 0 elsewhere, with its integral
/// image; the evidence's `valid` is the seen part (landing inside, margin) only, and its
/// `disparity` the current pair's (a header, valid until the next call).
class ResidualFlow {
 public:
  /// Validates the config (ConfigError naming the stereo.* key).
  ResidualFlow(const StereoConfig& config, const StereoCalib& calib);
  ~ResidualFlow();
  ResidualFlow(ResidualFlow&&) noexcept;
  ResidualFlow& operator=(ResidualFlow&&) noexcept;

  /// Sets the current frame's texture mask (config.min_texture) for the next compute; without
  /// a call (or with min_texture 0) texture does not limit the valid region.
  /// Precondition: `cur_gray` CV_8UC1 (else InputError).
  void set_texture(const cv::Mat& cur_gray);

  /// Computes the evidence of frame `frame` (Frame::index). `trusted` = motion.ok.
  /// Preconditions: `mixed_flow` CV_32FC2 and `disparity` CV_32F of one size (else InputError).
  /// The result (and residual()) stay valid until the next call; buffers are reused.
  const MotionEvidence& compute(int frame, const StereoMotion& motion, const cv::Mat& disparity, const cv::Mat& mixed_flow);

  /// Compensated order, step 1: the ego flow of `motion` at every pixel and the previous frame
  /// warped by it, warped(x) = prev(x + ego(x)) (bilinear), returned (valid until the next
  /// call). Pixels without depth take the flow of the homography fitted to the ego flow
  /// (ego_motion(); the identity when it is not ok), so the dense flow sees a coherent image
  /// there; they stay invalid. Preconditions: `prev_gray` CV_8UC1 and `disparity` CV_32F of
  /// one size (else InputError).
  const cv::Mat& warp_previous(const StereoMotion& motion, const cv::Mat& disparity, const cv::Mat& prev_gray);
  /// The homography fitted by the last warp_previous (ego_motion_from_flow).
  [[nodiscard]] const EgoMotion& ego_motion() const;
  /// Compensated order, step 2: the evidence from `residual_flow` (CV_32FC2), the flow measured
  /// from the current frame to warp_previous()'s image, which is the residual itself (mixed =
  /// ego + residual). Same scaling and validity as compute().
  const MotionEvidence& compute_compensated(int frame, const StereoMotion& motion, const cv::Mat& residual_flow);

  /// The residual magnitude r of the last call (CV_32F, 0 outside the valid region), in the
  /// evidence's units: sigmas when residual_normalize, else pixels.
  [[nodiscard]] const cv::Mat& residual() const;
  /// Where the last call measured a residual (CV_8U, 255): seen in the previous frame, with a
  /// depth and (with set_texture) texture along x. The evidence's `valid` is only the seen
  /// part, as MotionEvidence documents; pixels seen but not measured have evidence 0.
  [[nodiscard]] const cv::Mat& measured() const;
  /// The ego-motion flow of the last call (CV_32FC2) and where it came from depth (CV_8U).
  [[nodiscard]] const cv::Mat& ego_flow() const;
  [[nodiscard]] const cv::Mat& ego_valid() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// Min & Huang's segmentation (their 2.5): an Otsu threshold t on the residual magnitudes inside
/// `valid` (t at least config.seg_min_threshold), a closing of config.seg_close, connected
/// components (8-connected) with at least config.seg_min_area pixels, and their bounding boxes
/// (sides at least config.seg_min_side, at most config.seg_max_box_area of the frame). Preconditions: `residual` CV_32F, `valid`
/// CV_8U of one size.
[[nodiscard]] std::vector<cv::Rect2d> segment_residual(const cv::Mat& residual, const cv::Mat& valid,
                                                       const StereoConfig& config);

/// A 2-D homography H_cur_prev fitted (least squares) to the ego flow on a grid of valid pixels
/// (every `step` pixels), as the EgoMotion the particle filter and the track manager carry
/// their states through. ok = motion.ok and enough grid points; estimator "stereo".
[[nodiscard]] EgoMotion ego_motion_from_flow(const StereoMotion& motion, const cv::Mat& ego_flow, const cv::Mat& valid,
                                             int step = 16);

}  // namespace egotrack
