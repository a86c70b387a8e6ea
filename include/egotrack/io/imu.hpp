#pragma once
/// @file imu.hpp
/// Calibrated inertial camera motion between consecutive frames (what an IMU gives after
/// camera-IMU calibration, seed 003 Sec. 4) and the camera intrinsics, with their file formats.
///
/// Frames of motion: `R_cur_prev`, `t_cur_prev` map a point from the *previous* frame's camera
/// coordinates to the *current* frame's: X_cur = R_cur_prev * X_prev + t_cur_prev. Camera
/// coordinates are x right, y down, z forward (along the optical axis), metres.
/// With intrinsics K, the fundamental matrix of the pair is
/// F_cur_prev = K^-T [t_cur_prev]x R_cur_prev K^-1, so x_cur^T F_cur_prev x_prev = 0.

#include <filesystem>
#include <optional>
#include <vector>

#include <opencv2/core.hpp>

namespace egotrack {

/// The camera motion from frame `frame - 1` to frame `frame` (1-based frame numbers).
struct ImuSample {
  int frame = 0;                        ///< The current frame; the sample maps frame-1 -> frame.
  cv::Vec4d q_cur_prev{1, 0, 0, 0};     ///< Unit quaternion (w, x, y, z) of R_cur_prev.
  cv::Vec3d t_cur_prev{0, 0, 0};        ///< Translation, metres, in the current camera frame.
};

/// Rotation matrix of a unit quaternion (w, x, y, z); the quaternion is normalised first.
[[nodiscard]] cv::Matx33d quaternion_to_matrix(const cv::Vec4d& q_wxyz);
/// Unit quaternion (w, x, y, z), w >= 0, of a rotation matrix.
[[nodiscard]] cv::Vec4d matrix_to_quaternion(const cv::Matx33d& R);
/// Rotation angle of R, radians, in [0, pi].
[[nodiscard]] double rotation_angle(const cv::Matx33d& R);
/// Rotation matrix of a rotation vector (axis * angle, radians).
[[nodiscard]] cv::Matx33d rotation_from_vector(const cv::Vec3d& rvec);

/// The relative motion between two frames, as a rotation and translation.
struct RelativeMotion {
  cv::Matx33d R_cur_prev = cv::Matx33d::eye();
  cv::Vec3d t_cur_prev{0, 0, 0};
};

/// The motion from frame `prev` to frame `cur` (prev < cur), composed from the samples of
/// frames prev+1 .. cur (so a stride larger than one works). std::nullopt when a sample is
/// missing. `samples` must be sorted by frame (as read_imu_csv returns them).
[[nodiscard]] std::optional<RelativeMotion> imu_motion(const std::vector<ImuSample>& samples, int prev,
                                                       int cur);

/// F_cur_prev = K^-T [t]x R K^-1 (seed 003 Eq. 1 with K' = K), scaled to unit Frobenius norm.
[[nodiscard]] cv::Matx33d fundamental_from_motion(const cv::Matx33d& K, const RelativeMotion& motion);

/// Reads an IMU log. Format (CSV, one header line, then one row per frame, comma separated):
///   frame,qw,qx,qy,qz,tx,ty,tz
/// where row `frame` = k holds the motion from frame k-1 to frame k (ImuSample). Frames must
/// be consecutive and increasing. Throws InputError naming the file and line for a missing
/// file, a wrong column count, an unparsable number, a non-unit quaternion or a missing frame.
[[nodiscard]] std::vector<ImuSample> read_imu_csv(const std::filesystem::path& path);
/// Writes the format read_imu_csv reads (temporary file, then rename). Throws InputError
/// when the file cannot be written.
void write_imu_csv(const std::vector<ImuSample>& samples, const std::filesystem::path& path);

/// Reads a 3x3 camera matrix K from an OpenCV FileStorage file (YAML, XML or JSON) with key
/// `K` (or `camera_matrix`, as OpenCV's calibration tools write). Throws InputError naming the
/// file (and the line, when the parser reports one) when it does not parse, lacks the key, or
/// K is not an upper-triangular camera matrix with positive focal lengths.
[[nodiscard]] cv::Matx33d read_intrinsics(const std::filesystem::path& path);
/// Writes K (key `K`) and the image size (keys `width`, `height`) with cv::FileStorage.
void write_intrinsics(const cv::Matx33d& K, cv::Size image_size, const std::filesystem::path& path);

}  // namespace egotrack
