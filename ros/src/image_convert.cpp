#include "image_convert.hpp"

#include <cstring>

#include <fmt/format.h>
#include <opencv2/imgproc.hpp>

namespace egotrack_ros {

namespace {

struct Layout {
  int channels = 0;
  int code = -1;  // cv::cvtColor code to BGR; -1 = copy
};

Layout layout_of(const std::string& encoding) {
  if (encoding == "mono8" || encoding == "8UC1") return {1, cv::COLOR_GRAY2BGR};
  if (encoding == "bgr8" || encoding == "8UC3") return {3, -1};
  if (encoding == "rgb8") return {3, cv::COLOR_RGB2BGR};
  if (encoding == "bgra8" || encoding == "8UC4") return {4, cv::COLOR_BGRA2BGR};
  if (encoding == "rgba8") return {4, cv::COLOR_RGBA2BGR};
  return {};
}

}  // namespace

std::string to_bgr(const sensor_msgs::Image& msg, cv::Mat& bgr) {
  const Layout layout = layout_of(msg.encoding);
  if (layout.channels == 0) {
    return fmt::format("image encoding '{}' cannot be read (egotrack reads {})", msg.encoding, kReadableEncodings);
  }
  if (msg.width == 0 || msg.height == 0 || msg.width > 16384 || msg.height > 16384) {
    return fmt::format("image size {}x{} is empty or too large", msg.width, msg.height);
  }
  const std::size_t row = static_cast<std::size_t>(msg.width) * static_cast<std::size_t>(layout.channels);
  const std::size_t need = static_cast<std::size_t>(msg.step) * (msg.height - 1) + row;
  if (msg.step < row || msg.data.size() < need) {
    return fmt::format("image data holds {} bytes, {}x{} {} with step {} needs {}", msg.data.size(), msg.width,
                       msg.height, msg.encoding, msg.step, need);
  }
  // A header over the message's bytes: no copy before the conversion itself.
  const cv::Mat view(static_cast<int>(msg.height), static_cast<int>(msg.width), CV_8UC(layout.channels),
                     const_cast<std::uint8_t*>(msg.data.data()), msg.step);
  if (layout.code < 0) {
    view.copyTo(bgr);
  } else {
    cv::cvtColor(view, bgr, layout.code);
  }
  return {};
}

void to_message(const cv::Mat& bgr, sensor_msgs::Image& msg) {
  msg.encoding = "bgr8";
  msg.is_bigendian = 0;
  msg.width = static_cast<std::uint32_t>(bgr.cols);
  msg.height = static_cast<std::uint32_t>(bgr.rows);
  msg.step = static_cast<std::uint32_t>(bgr.cols * 3);
  msg.data.resize(static_cast<std::size_t>(msg.step) * msg.height);
  for (int y = 0; y < bgr.rows; ++y) {
    std::memcpy(msg.data.data() + static_cast<std::size_t>(y) * msg.step, bgr.ptr(y), msg.step);
  }
}

}  // namespace egotrack_ros
