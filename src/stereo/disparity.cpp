#include "egotrack/stereo/disparity.hpp"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>
#include <opencv2/calib3d.hpp>

#include "egotrack/core/error.hpp"
#include "core/format.hpp"

namespace egotrack {
struct DisparityEstimator::Impl {
  StereoConfig config;
  cv::Ptr<cv::StereoSGBM> sgbm;
  int levels = 16;
  cv::Mat padded_left, padded_right;
  cv::Mat raw;        // CV_16S, disparity x 16
  cv::Mat disparity;  // CV_32F, pixels

  explicit Impl(const StereoConfig& c) : config((validate(c), c)) {
    const int b = config.block_size;
    levels = (config.num_disparities + 15) / 16 * 16;
    sgbm = cv::StereoSGBM::create(0, levels, b, 8 * b * b, 32 * b * b, config.disp12_max_diff,
                                  0, config.uniqueness, config.speckle_window, config.speckle_range,
                                  config.three_way ? cv::StereoSGBM::MODE_SGBM_3WAY : cv::StereoSGBM::MODE_SGBM);
  }

  const cv::Mat& compute(const cv::Mat& left, const cv::Mat& right) {
    if (left.type() != CV_8UC1 || right.type() != CV_8UC1) {
      throw InputError("disparity: left and right images must be 8-bit grey");
    }
    if (left.size() != right.size()) {
      throw InputError(fmt::format("disparity: left image {} and right image {} differ in size", size_text(left.size()),
                                   size_text(right.size())));
    }
    // SGBM leaves the first num_disparities columns unmatched. Padding both images on the left
    // (edge pixels repeated) lets those columns match wherever the true disparity is at most
    // the column (the match then lies inside the right image); the rest stays unmatched or
    // fails the uniqueness test.
    cv::copyMakeBorder(left, padded_left, 0, 0, levels, 0, cv::BORDER_REPLICATE);
    cv::copyMakeBorder(right, padded_right, 0, 0, levels, 0, cv::BORDER_REPLICATE);
    sgbm->compute(padded_left, padded_right, raw);
    disparity.create(left.size(), CV_32F);
    const float min_d = static_cast<float>(config.min_disparity);
    for (int y = 0; y < disparity.rows; ++y) {
      const short* s = raw.ptr<short>(y) + levels;
      float* d = disparity.ptr<float>(y);
      for (int x = 0; x < disparity.cols; ++x) {
        const float v = static_cast<float>(s[x]) * (1.0f / 16.0f);
        // A match beyond the right image's left edge (x - d < 0) is a match with padding.
        d[x] = (v >= min_d && v > 0.0f && v <= static_cast<float>(x)) ? v : 0.0f;
      }
    }
    return disparity;
  }
};

DisparityEstimator::DisparityEstimator(const StereoConfig& config) : impl_(std::make_unique<Impl>(config)) {}
DisparityEstimator::~DisparityEstimator() = default;
DisparityEstimator::DisparityEstimator(DisparityEstimator&&) noexcept = default;
DisparityEstimator& DisparityEstimator::operator=(DisparityEstimator&&) noexcept = default;
const cv::Mat& DisparityEstimator::compute(const cv::Mat& left, const cv::Mat& right) { return impl_->compute(left, right); }

DisparityError disparity_error(const cv::Mat& estimate, const cv::Mat& truth, const cv::Mat& mask) {
  if (estimate.type() != CV_32F || truth.type() != CV_32F || estimate.size() != truth.size()) {
    throw InputError("disparity_error: estimate and truth must be CV_32F maps of one size");
  }
  if (!mask.empty() && (mask.type() != CV_8U || mask.size() != truth.size())) {
    throw InputError("disparity_error: mask must be CV_8U of the maps' size");
  }
  DisparityError e;
  double sum = 0.0;
  long long bad = 0, truth_valid = 0;
  for (int y = 0; y < truth.rows; ++y) {
    const float* d = estimate.ptr<float>(y);
    const float* g = truth.ptr<float>(y);
    const uchar* m = mask.empty() ? nullptr : mask.ptr<uchar>(y);
    for (int x = 0; x < truth.cols; ++x) {
      if ((m && !m[x]) || !(g[x] > 0)) continue;
      ++truth_valid;
      if (!(d[x] > 0)) continue;
      const double err = std::abs(static_cast<double>(d[x]) - g[x]);
      sum += err;
      bad += err > 1.0;
      ++e.pixels;
    }
  }
  if (e.pixels > 0) {
    e.mean_abs = sum / e.pixels;
    e.bad1 = static_cast<double>(bad) / e.pixels;
  }
  if (truth_valid > 0) e.density = static_cast<double>(e.pixels) / static_cast<double>(truth_valid);
  return e;
}

}  // namespace egotrack
