#pragma once
/// @file format.hpp (private)
/// How messages write an image size: "WxH", as the command line takes it (--size, --resize).

#include <string>

#include <fmt/format.h>
#include <opencv2/core.hpp>

namespace egotrack {

/// "640x480".
[[nodiscard]] inline std::string size_text(cv::Size s) { return fmt::format("{}x{}", s.width, s.height); }

}  // namespace egotrack
