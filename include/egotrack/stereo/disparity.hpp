#pragma once
/// @file disparity.hpp
/// Dense disparity of a rectified stereo pair (for Min & Huang's stereo residual flow) by
/// semi-global matching (cv::StereoSGBM), and its error against a true disparity. The rig itself
/// (StereoCalib) is in core/camera.hpp, its file format in io/calibration.hpp, disparity PNGs in
/// io/ground_truth.hpp.
///
/// Conventions: the pair is rectified and the right camera sits to the right of the left one,
/// so a point appears d = x_left - x_right pixels further left in the right image. Disparity
/// maps are CV_32F in pixels, indexed by the left image, with 0 = invalid (the KITTI
/// convention).

#include <memory>

#include <opencv2/core.hpp>

#include "egotrack/stereo/config.hpp"

namespace egotrack {

/// Dense disparity of a rectified pair with cv::StereoSGBM (minDisparity 0,
/// config.num_disparities rounded up to a multiple of 16 levels, P1 = 8 * block^2, P2 = 32 * block^2 as OpenCV recommends
/// for grey images), converted to CV_32F pixels; matches below config.min_disparity, and
/// SGBM's unmatched pixels, are 0. Both images are padded on the left by num_disparities
/// columns first, so the left border is matched too where the match lies inside the right image.
///
/// The output buffer is allocated once per image size and reused (no per-frame allocation).
class DisparityEstimator {
 public:
  /// Validates the config (ConfigError naming the stereo.* key).
  explicit DisparityEstimator(const StereoConfig& config = {});
  ~DisparityEstimator();
  DisparityEstimator(DisparityEstimator&&) noexcept;
  DisparityEstimator& operator=(DisparityEstimator&&) noexcept;

  /// Disparity of the left image, CV_32F pixels (0 = invalid); valid until the next call.
  /// Preconditions: `left` and `right` are CV_8UC1 of one size (else InputError).
  const cv::Mat& compute(const cv::Mat& left, const cv::Mat& right);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// How far an estimated disparity map is from the truth.
struct DisparityError {
  double mean_abs = 0.0;  ///< Mean |d - d_gt| over pixels valid in both, pixels.
  double bad1 = 0.0;      ///< Share of those pixels with |d - d_gt| > 1 px.
  double density = 0.0;   ///< Share of ground-truth-valid pixels (inside the mask) the estimate covers.
  int pixels = 0;         ///< Pixels scored (valid in both).
};

/// Scores `estimate` against `truth` (both CV_32F, 0 = invalid) over the pixels where `mask`
/// (CV_8U, optional) is non-zero. Throws InputError when the sizes or types differ.
[[nodiscard]] DisparityError disparity_error(const cv::Mat& estimate, const cv::Mat& truth, const cv::Mat& mask = {});

}  // namespace egotrack
