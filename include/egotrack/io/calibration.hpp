#pragma once
/// @file calibration.hpp
/// Camera calibration files: the intrinsics K of one camera and the calibration of a
/// rectified stereo pair (StereoCalib), both OpenCV FileStorage (YAML, XML or JSON, chosen by
/// the extension), so OpenCV's own calibration tools can write them.

#include <filesystem>

#include <opencv2/core.hpp>

#include "egotrack/core/camera.hpp"

namespace egotrack {

/// Reads a 3x3 camera matrix K from an OpenCV FileStorage file (YAML, XML or JSON) with key
/// `K` (or `camera_matrix`, as OpenCV's calibration tools write). Throws InputError naming the
/// file (and the line, when the parser reports one) when it does not parse, lacks the key, or
/// K is not an upper-triangular camera matrix with positive focal lengths. With `image_size`,
/// stores there the image size the file says K is for (keys `width`, `height`, as
/// write_intrinsics writes them; 0x0 when absent), so that K of another size can be refused.
[[nodiscard]] cv::Matx33d read_intrinsics(const std::filesystem::path& path, cv::Size* image_size = nullptr);
/// Writes K (key `K`) and the image size (keys `width`, `height`) with cv::FileStorage.
void write_intrinsics(const cv::Matx33d& K, cv::Size image_size, const std::filesystem::path& path);

/// Reads a calibration written by write_stereo_calib (OpenCV YAML/XML/JSON FileStorage, keys
/// `K` (3x3), `baseline` (metres), optional `width` and `height`).
/// Throws InputError naming the file when it is missing, unparsable, or breaks an invariant.
[[nodiscard]] StereoCalib read_stereo_calib(const std::filesystem::path& path);
/// Writes `calib` with cv::FileStorage (the format read_stereo_calib reads). Throws InputError
/// naming the file when it cannot be written.
void write_stereo_calib(const StereoCalib& calib, const std::filesystem::path& path);

}  // namespace egotrack
