#pragma once
/// @file imu_log.hpp
/// The IMU log: one calibrated camera motion per frame (ImuSample), as CSV.

#include <filesystem>
#include <vector>

#include "egotrack/core/camera.hpp"

namespace egotrack {

/// Reads an IMU log. Format (CSV, one header line, then one row per frame, comma separated):
///   frame,qw,qx,qy,qz,tx,ty,tz
/// where row `frame` = k holds the motion from frame k-1 to frame k (ImuSample). Frames must
/// be consecutive and increasing. Throws InputError naming the file and line for a missing
/// file, a wrong column count, an unparsable number, a non-unit quaternion or a missing frame.
[[nodiscard]] std::vector<ImuSample> read_imu_csv(const std::filesystem::path& path);
/// Writes the format read_imu_csv reads (temporary file, then rename). Throws InputError
/// when the file cannot be written.
void write_imu_csv(const std::vector<ImuSample>& samples, const std::filesystem::path& path);

}  // namespace egotrack
