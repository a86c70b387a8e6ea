#pragma once
/// @file imu_prior.hpp
/// The IMU's prior for registration (Jung et al. 2020, Sec. 3-4): the camera motion between
/// two processed frames composed from per-frame IMU samples, and the fundamental matrix that
/// motion implies, from which the epipolar background split starts.
///
/// With intrinsics K, the fundamental matrix of a pair is
/// F_cur_prev = K^-T [t_cur_prev]x R_cur_prev K^-1, so x_cur^T F_cur_prev x_prev = 0.

#include <optional>
#include <span>
#include <vector>

#include <opencv2/core.hpp>

#include "egotrack/core/camera.hpp"

namespace egotrack {

/// The motion from frame `prev` to frame `cur` (prev < cur), composed from the samples of
/// frames prev+1 .. cur (so a stride larger than one works). std::nullopt when a sample is
/// missing. `samples` must be sorted by frame (as read_imu_csv returns them).
[[nodiscard]] std::optional<RelativeMotion> imu_motion(const std::vector<ImuSample>& samples, int prev,
                                                       int cur);

/// The direction of t_cur_prev (unit length) that makes the most correspondences fit
/// F = K^-T [t]x R K^-1 within `threshold` pixels of their epipolar lines, for a known rotation
/// (a gyroscope's). With R known, x_cur^T [t]x R x_prev = 0 is linear in t, so two
/// correspondences fix it: a RANSAC over pairs (fixed seed, `iterations` draws), then a least-
/// squares refit on the inliers. std::nullopt when fewer than two correspondences fit.
/// Precondition: prev.size() == cur.size().
[[nodiscard]] std::optional<cv::Vec3d> translation_given_rotation(const cv::Matx33d& K, const cv::Matx33d& R_cur_prev,
                                                                  std::span<const cv::Point2f> prev,
                                                                  std::span<const cv::Point2f> cur, double threshold,
                                                                  int iterations = 200);

/// One gyroscope reading: angular velocity (rad/s) in the IMU's own axes at `time` (seconds).
struct GyroSample {
  double time = 0.0;
  cv::Vec3d omega{0, 0, 0};
};

/// Integrates gyroscope readings between frames into R_cur_prev for the epipolar prior, as a
/// live IMU (the ROS node's sensor_msgs/Imu) gives them. `R_camera_imu` maps the IMU's axes to
/// the camera's (x right, y down, z forward): X_camera = R_camera_imu * X_imu.
///
/// Readings are held piecewise constant from their time to the next one's (the last one to the
/// frame). Readings older than the last frame are dropped, so memory stays bounded.
class GyroIntegrator {
 public:
  explicit GyroIntegrator(const cv::Matx33d& R_camera_imu = cv::Matx33d::eye()) : R_ci_(R_camera_imu) {}
  /// Adds a reading; readings must come in time order (an older one is ignored and false
  /// returned).
  bool add(const GyroSample& sample);
  /// The camera's rotation from the previous call's time to `frame_time`, in camera axes, or
  /// std::nullopt on the first call, when `frame_time` does not advance, or when no reading
  /// covers the interval (the IMU is silent or late by more than `max_gap` seconds).
  [[nodiscard]] std::optional<cv::Matx33d> rotation_to(double frame_time, double max_gap = 0.1);
  /// Forgets the readings and the last frame time.
  void reset();

 private:
  cv::Matx33d R_ci_;
  std::vector<GyroSample> samples_;
  std::optional<double> last_frame_;
};

}  // namespace egotrack
