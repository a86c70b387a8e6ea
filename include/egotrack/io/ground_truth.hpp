#pragma once
/// @file ground_truth.hpp
/// Ground truth beyond boxes (those are MOTChallenge files, mot.hpp): the true camera poses
/// of a sequence and true disparity maps, as the synthetic scenes write them and the stereo
/// evaluation reads them.

#include <filesystem>
#include <vector>

#include <opencv2/core.hpp>

#include "egotrack/core/camera.hpp"

namespace egotrack {

/// Reads camera poses (camera_gt.csv: a header, then frame,cx,cy,cz,qw,qx,qy,qz per line:
/// centre and the unit quaternion of R_world_cam). Throws InputError naming the file and line
/// when it is missing or malformed.
[[nodiscard]] std::vector<CameraPose> read_camera_gt_csv(const std::filesystem::path& path);
/// Writes the format read_camera_gt_csv reads (temporary file, then rename). Throws
/// InputError when the file cannot be written.
void write_camera_gt_csv(const std::vector<CameraPose>& poses, const std::filesystem::path& path);

/// Writes a disparity map (CV_32F pixels, 0 = invalid) as a KITTI-style 16-bit PNG:
/// value = round(d * 256), 0 = invalid, so 1/256 px resolution up to 255.99 px (larger values
/// are clamped). Throws InputError naming the file when it cannot be written.
void write_disparity_png(const cv::Mat& disparity, const std::filesystem::path& path);
/// Reads a disparity PNG written by write_disparity_png (CV_32F pixels, 0 = invalid).
/// Throws InputError naming the file when it is missing or not a 16-bit single-channel image.
[[nodiscard]] cv::Mat read_disparity_png(const std::filesystem::path& path);

}  // namespace egotrack
