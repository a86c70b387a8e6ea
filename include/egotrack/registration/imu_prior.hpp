#pragma once
/// @file imu_prior.hpp
/// The IMU's prior for registration (Jung et al. 2020, Sec. 3-4): the camera motion between
/// two processed frames composed from per-frame IMU samples, and the fundamental matrix that
/// motion implies, from which the epipolar background split starts.
///
/// With intrinsics K, the fundamental matrix of a pair is
/// F_cur_prev = K^-T [t_cur_prev]x R_cur_prev K^-1, so x_cur^T F_cur_prev x_prev = 0.

#include <optional>
#include <vector>

#include <opencv2/core.hpp>

#include "egotrack/core/camera.hpp"

namespace egotrack {

/// The motion from frame `prev` to frame `cur` (prev < cur), composed from the samples of
/// frames prev+1 .. cur (so a stride larger than one works). std::nullopt when a sample is
/// missing. `samples` must be sorted by frame (as read_imu_csv returns them).
[[nodiscard]] std::optional<RelativeMotion> imu_motion(const std::vector<ImuSample>& samples, int prev,
                                                       int cur);

/// F_cur_prev = K^-T [t]x R K^-1 (Jung et al. Eq. 1 with K' = K), scaled to unit Frobenius norm.
[[nodiscard]] cv::Matx33d fundamental_from_motion(const cv::Matx33d& K, const RelativeMotion& motion);

}  // namespace egotrack
