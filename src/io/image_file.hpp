#pragma once
/// @file image_file.hpp (private)
/// Writing an image file where a failure must become our own error: cv::imwrite reports some
/// failures by returning false and others (an unknown extension, a type the codec cannot
/// take) by throwing cv::Exception; callers want one answer.

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

namespace egotrack {

/// cv::imwrite(path, image, params), false when it fails either way.
[[nodiscard]] bool try_imwrite(const std::filesystem::path& path, const cv::Mat& image,
                               const std::vector<int>& params = {});

/// What makes an image file unusable before it is decoded, or nullopt: it cannot be opened
/// ("cannot open: Permission denied"), or it is a JPEG or PNG cut short (no end marker in
/// its last bytes; libjpeg would only print "Premature end of JPEG file" and fill the rest of
/// the frame with grey). Reads the file's tail only.
[[nodiscard]] std::optional<std::string> image_file_problem(const std::filesystem::path& path);

}  // namespace egotrack
