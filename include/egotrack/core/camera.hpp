#pragma once
/// @file camera.hpp
/// Camera geometry as values: rotations (quaternion, matrix, rotation vector), the relative
/// motion between two frames, a camera's pose, what an IMU gives per frame, and a rectified
/// stereo rig. They sit in core because registration, stereo, synthetic scenes and the file
/// formats all speak them, and none of those should include another for a type.
///
/// Camera coordinates are x right, y down, z forward (along the optical axis), metres.
/// A motion named `_cur_prev` maps a point from the *previous* frame's camera coordinates to
/// the *current* frame's: X_cur = R_cur_prev * X_prev + t_cur_prev.

#include <opencv2/core.hpp>

namespace egotrack {

/// Rotation matrix of a unit quaternion (w, x, y, z); the quaternion is normalised first.
[[nodiscard]] cv::Matx33d quaternion_to_matrix(const cv::Vec4d& q_wxyz);
/// Unit quaternion (w, x, y, z), w >= 0, of a rotation matrix.
[[nodiscard]] cv::Vec4d matrix_to_quaternion(const cv::Matx33d& R);
/// Rotation angle of R, radians, in [0, pi].
[[nodiscard]] double rotation_angle(const cv::Matx33d& R);
/// Rotation matrix of a rotation vector (axis * angle, radians).
[[nodiscard]] cv::Matx33d rotation_from_vector(const cv::Vec3d& rvec);
/// Rotation vector (axis * angle, radians) of a rotation matrix: rotation_from_vector's inverse.
[[nodiscard]] cv::Vec3d rotation_vector(const cv::Matx33d& R);

/// The relative motion between two frames, as a rotation and translation.
struct RelativeMotion {
  cv::Matx33d R_cur_prev = cv::Matx33d::eye();
  cv::Vec3d t_cur_prev{0, 0, 0};
};

/// F_cur_prev = K^-T [t]x R K^-1 (Jung et al. Eq. 1 with K' = K), scaled to unit Frobenius norm.
[[nodiscard]] cv::Matx33d fundamental_from_motion(const cv::Matx33d& K, const RelativeMotion& motion);

/// The camera motion between two processed frames as a live IMU measured it (Tracker::
/// set_motion_prior). A gyroscope alone gives the rotation but not the translation: then
/// `translation_known` is false, t_cur_prev is ignored and the epipolar estimator fits the
/// translation's direction to the matches under the known rotation.
struct MotionPrior {
  RelativeMotion motion;
  bool translation_known = true;
};

/// One camera pose: X_world = R_world_cam * X_cam + centre.
struct CameraPose {
  int frame = 0;
  cv::Matx33d R_world_cam = cv::Matx33d::eye();
  cv::Vec3d centre{0, 0, 0};
};

/// The camera motion from frame `frame - 1` to frame `frame` (1-based frame numbers), as a
/// calibrated IMU gives it after camera-IMU calibration (Jung et al. 2020, Sec. 4).
struct ImuSample {
  int frame = 0;                        ///< The current frame; the sample maps frame-1 -> frame.
  cv::Vec4d q_cur_prev{1, 0, 0, 0};     ///< Unit quaternion (w, x, y, z) of R_cur_prev.
  cv::Vec3d t_cur_prev{0, 0, 0};        ///< Translation, metres, in the current camera frame.
};

/// Calibration of a rectified stereo pair.
///
/// Conventions: both cameras have the intrinsics K and the right camera sits `baseline`
/// metres to the right of the left one (along the left camera's x axis), so a point at depth
/// Z appears d = x_left - x_right = f * B / Z pixels further left in the right image.
/// Invariants (checked by read_stereo_calib): K(0,0) = fx > 0, K(1,1) = fy > 0, baseline > 0.
/// fx and fy may differ; disparity is along x, so depth uses fx.
struct StereoCalib {
  cv::Matx33d K = cv::Matx33d::eye();  ///< Intrinsics of both (rectified) cameras, pixels.
  double baseline = 0.0;               ///< Right camera centre - left camera centre along x, metres.
  cv::Size image_size;                 ///< Image size the calibration is for (0x0 = unknown).

  /// Depth (z along the optical axis, metres) of a disparity in pixels; 0 for d <= 0.
  [[nodiscard]] double depth(double disparity) const { return disparity > 0 ? K(0, 0) * baseline / disparity : 0.0; }
  /// Disparity in pixels of a depth in metres; 0 for z <= 0.
  [[nodiscard]] double disparity(double depth) const { return depth > 0 ? K(0, 0) * baseline / depth : 0.0; }
};

}  // namespace egotrack
