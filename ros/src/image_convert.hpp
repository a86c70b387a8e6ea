#pragma once
// sensor_msgs/Image to the BGR frames the pipeline reads, and back for the overlay.

#include <string>

#include <opencv2/core.hpp>
#include <sensor_msgs/Image.h>

namespace egotrack_ros {

/// The encodings to_bgr reads: 8-bit grey and colour.
inline constexpr const char* kReadableEncodings = "mono8, 8UC1, bgr8, 8UC3, rgb8, bgra8, 8UC4, rgba8";

/// Converts `msg` into `bgr` (CV_8UC3), reusing its buffer when the size matches. Returns ""
/// on success, else what is wrong, naming it ("image encoding '16UC1' cannot be read (...)",
/// "image data holds 100 bytes, 640x480 bgr8 with step 1920 needs 921600").
///
/// Written here rather than through cv_bridge::toCvCopy, which allocates a fresh image per
/// message (fresh memory costs about 2 ms per 640x480 colour frame on these machines).
[[nodiscard]] std::string to_bgr(const sensor_msgs::Image& msg, cv::Mat& bgr);

/// Fills `msg` (bgr8) from `bgr`, reusing msg.data's capacity.
void to_message(const cv::Mat& bgr, sensor_msgs::Image& msg);

}  // namespace egotrack_ros
