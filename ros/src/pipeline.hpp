#pragma once
// The node's pipeline behind a C++17 wall. Debian 12's ROS message headers (std_msgs/Header.h
// and every other pregenerated one) use std::allocator<void>::rebind, which C++20 removed, so
// the ROS side of ros/ is compiled as C++17; egotrack's own headers need C++20 (concepts).
// This header is the only meeting point: plain std and OpenCV types. pipeline.cpp (C++20)
// holds the Config, the Tracker, the Renderer and the gyroscope integration.

#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <opencv2/core.hpp>

namespace egotrack_ros {

/// One confirmed track of a processed image.
struct TrackBox {
  int id = 0;
  double x = 0, y = 0, width = 0, height = 0;  ///< top-left corner and size, pixels
  double confidence = 0;
  cv::Scalar colour;  ///< the overlay's BGR colour of this id
};

/// The ego-motion from the previous processed image to this one.
struct EgoResult {
  bool ok = false;
  std::string model;
  cv::Matx33d H_cur_prev = cv::Matx33d::eye();
  int inliers = 0;
  double rms = 0;
};

/// What one processed image gave.
struct PipelineOutput {
  bool first = true;  ///< the first image since the start or a reset: no ego-motion
  EgoResult ego;
  std::vector<TrackBox> tracks;
  bool restarted = false;  ///< the tracker was restarted for this image (intrinsics changed)
};

/// The configuration as the program builds it: the defaults, the YAML file (when not empty),
/// then each key=value (values in YAML text) in order, then validate(). Throws
/// egotrack::ConfigError / InputError with the program's messages.
struct PipelineSettings {
  std::string config_file;
  std::vector<std::pair<std::string, std::string>> sets;
};

/// Whether `key` is a configuration key whose values are text (so a parameter's string is
/// quoted, not parsed as YAML); false for unknown keys.
[[nodiscard]] bool config_key_is_text(const std::string& key);

class Pipeline {
 public:
  /// Builds the configuration (and one Tracker from it, so that what the Tracker refuses
  /// fails here). `R_camera_imu` maps the IMU's axes to the camera's.
  Pipeline(const PipelineSettings& settings, const cv::Matx33d& R_camera_imu);
  ~Pipeline();
  Pipeline(const Pipeline&) = delete;
  Pipeline& operator=(const Pipeline&) = delete;

  /// "estimator two-pass, evidence difference, 0 threads", for the start-up log line.
  [[nodiscard]] std::string describe() const;
  /// Whether the configured estimator takes intrinsics and the gyroscope (ego.kind epipolar).
  [[nodiscard]] bool uses_intrinsics() const;

  /// Adds a gyroscope reading (rad/s, IMU axes, time in seconds); false when older than the
  /// last one (ignored).
  bool add_gyro(double time, const cv::Vec3d& omega);

  /// The camera's rotation R_cur_prev from the previous call's `stamp` to this one, integrated
  /// from the readings (nullopt on the first call, or when a gap exceeds `max_gap` seconds).
  /// add_gyro and this are not thread-safe against each other: the caller locks.
  [[nodiscard]] std::optional<cv::Matx33d> gyro_rotation_to(double stamp, double max_gap);

  /// Processes one image: `bgr` CV_8UC3, `index` counts the images received, `stamp` in
  /// seconds. `K` the intrinsics that fit the image (or nullopt); with uses_intrinsics() they
  /// and `rotation` (gyro_rotation_to) feed the epipolar prior; a change of K restarts the
  /// tracker. The result holds until the next call.
  const PipelineOutput& process(const cv::Mat& bgr, int index, double stamp, const std::string& source,
                                const std::optional<cv::Matx33d>& K, const std::optional<cv::Matx33d>& rotation);
  /// The particle overlay of the last processed image (the video's frame).
  const cv::Mat& render();
  /// Forgets the tracks and the previous image: the next image is treated as the first.
  void reset();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace egotrack_ros
