#pragma once
/// @file pipeline.hpp
/// Min & Huang's stereo residual flow, per frame (their stereo-motion fusion): disparity of the
/// current pair, mixed flow from the current left frame to the previous one, visual odometry, ego
/// flow, residual flow as a MotionEvidence, and Min & Huang's boxes. Feed its `ego` and `evidence`
/// to Tracker::process(frame, ego, evidence) to run the particle filter, clusters and tracks on it.

#include <memory>
#include <vector>

#include <opencv2/core.hpp>

#include "egotrack/core/camera.hpp"
#include "egotrack/stereo/config.hpp"
#include "egotrack/stereo/odometry.hpp"
#include "egotrack/core/types.hpp"

namespace egotrack {

/// Wall time of each stereo stage for one frame, milliseconds.
struct StereoTimes {
  double disparity = 0, flow = 0, odometry = 0, residual = 0, segmentation = 0;
  [[nodiscard]] double total() const { return disparity + flow + odometry + residual + segmentation; }
};

/// What StereoPipeline::process produced for one frame. The cv::Mat members and `evidence`
/// refer to the pipeline's buffers: valid until the next call.
struct StereoResult {
  int frame = 0;                       ///< Frame::index of the left frame.
  bool first = true;                   ///< First frame: disparity only, no flow or motion.
  cv::Mat disparity;                   ///< Current pair, CV_32F pixels, 0 = invalid.
  cv::Mat flow;                        ///< Mixed flow current -> previous, CV_32FC2.
  StereoMotion motion;                 ///< Visual odometry (V, W), previous -> current.
  EgoMotion ego;                       ///< The homography of the ego flow (for the filter).
  const MotionEvidence* evidence = nullptr;  ///< Residual-flow evidence; null on the first frame.
  cv::Mat residual;                    ///< Residual magnitude (evidence units), CV_32F.
  cv::Mat measured;                    ///< Where the residual was measured, CV_8U (ResidualFlow::measured).
  std::vector<cv::Rect2d> boxes;       ///< Min & Huang's segmentation of the residual.
  StereoTimes times;
};

/// Runs the stereo stages frame after frame.
///
/// Preconditions: frames come in order; left and right of one call have one size, which stays
/// the size of the first call (else InputError naming the frame's source).
class StereoPipeline {
 public:
  /// Validates the config (ConfigError naming the stereo.* key). A calibration whose
  /// image_size is set must match the frames (checked on the first frame).
  StereoPipeline(const StereoConfig& config, const StereoCalib& calib);
  ~StereoPipeline();
  StereoPipeline(StereoPipeline&&) noexcept;
  StereoPipeline& operator=(StereoPipeline&&) noexcept;

  /// Processes the next rectified pair.
  const StereoResult& process(const Frame& left, const Frame& right);
  /// As process(), with the disparity of the current pair given (CV_32F pixels, 0 = invalid;
  /// e.g. from another matcher, a depth camera, or the ground truth): no SGBM runs. It is
  /// copied. Throws InputError when its size or type does not fit `left`.
  const StereoResult& process(const Frame& left, const cv::Mat& disparity);
  /// Forgets the previous frame; the next one is treated as the first.
  void reset();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace egotrack
