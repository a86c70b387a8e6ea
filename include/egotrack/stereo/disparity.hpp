#pragma once
/// @file stereo.hpp
/// The stereo rig (seed 002): calibration of a rectified pair, its file format, and dense
/// disparity by semi-global matching (cv::StereoSGBM).
///
/// Conventions: the pair is rectified; both cameras have the intrinsics K and the right camera
/// sits `baseline` metres to the right of the left one (along the left camera's x axis), so a
/// point at depth Z appears d = x_left - x_right = f * B / Z pixels further left in the right
/// image. Disparity maps are CV_32F in pixels, indexed by the left image, with 0 = invalid
/// (the KITTI convention).

#include <filesystem>
#include <memory>

#include <opencv2/core.hpp>

#include "egotrack/stereo/config.hpp"

namespace egotrack {

/// Calibration of a rectified stereo pair.
///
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

/// Reads a calibration written by write_stereo_calib (OpenCV YAML/XML/JSON FileStorage, keys
/// `K` (3x3), `baseline` (metres), optional `width` and `height`).
/// Throws InputError naming the file when it is missing, unparsable, or breaks an invariant.
[[nodiscard]] StereoCalib read_stereo_calib(const std::filesystem::path& path);
/// Writes `calib` with cv::FileStorage (the format read_stereo_calib reads). Throws InputError
/// naming the file when it cannot be written.
void write_stereo_calib(const StereoCalib& calib, const std::filesystem::path& path);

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

/// Writes a disparity map (CV_32F pixels, 0 = invalid) as a KITTI-style 16-bit PNG:
/// value = round(d * 256), 0 = invalid, so 1/256 px resolution up to 255.99 px (larger values
/// are clamped). Throws InputError naming the file when it cannot be written.
void write_disparity_png(const cv::Mat& disparity, const std::filesystem::path& path);
/// Reads a disparity PNG written by write_disparity_png (CV_32F pixels, 0 = invalid).
/// Throws InputError naming the file when it is missing or not a 16-bit single-channel image.
[[nodiscard]] cv::Mat read_disparity_png(const std::filesystem::path& path);

}  // namespace egotrack
