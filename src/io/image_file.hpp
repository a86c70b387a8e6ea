#pragma once
/// @file image_file.hpp (private)
/// Writing an image file where a failure must become our own error: cv::imwrite reports some
/// failures by returning false and others (an unknown extension, a type the codec cannot
/// take) by throwing cv::Exception; callers want one answer.

#include <filesystem>
#include <vector>

#include <opencv2/core.hpp>

namespace egotrack {

/// cv::imwrite(path, image, params), false when it fails either way.
[[nodiscard]] bool try_imwrite(const std::filesystem::path& path, const cv::Mat& image,
                               const std::vector<int>& params = {});

}  // namespace egotrack
