#include "egotrack/evidence/dense_flow.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include <opencv2/imgproc.hpp>
#include <opencv2/video/tracking.hpp>

#include "egotrack/core/error.hpp"
#include "egotrack/core/parallel.hpp"

namespace egotrack {

struct DenseFlow::Impl {
  cv::Ptr<cv::DISOpticalFlow> dis;
  cv::Mat forward, backward;

  Impl(DisPreset preset, int finest_scale, int patch_stride) {
    switch (preset) {
      case DisPreset::Ultrafast: dis = cv::DISOpticalFlow::create(cv::DISOpticalFlow::PRESET_ULTRAFAST); break;
      case DisPreset::Fast: dis = cv::DISOpticalFlow::create(cv::DISOpticalFlow::PRESET_FAST); break;
      case DisPreset::Medium: dis = cv::DISOpticalFlow::create(cv::DISOpticalFlow::PRESET_MEDIUM); break;
    }
    if (!dis) throw ConfigError("evidence.flow.preset: unknown DIS preset", "evidence.flow.preset");
    if (finest_scale >= 0) dis->setFinestScale(finest_scale);
    if (patch_stride > 0) dis->setPatchStride(std::min(patch_stride, dis->getPatchSize()));
  }

  void run(const cv::Mat& a, const cv::Mat& b, cv::Mat& flow) {
    flow.create(a.size(), CV_32FC2);
    // DIS takes a flow buffer of the right size and type as its initial flow: start from 0.
    flow.setTo(cv::Scalar::all(0));
    dis->calc(a, b, flow);
  }
};

DenseFlow::DenseFlow(DisPreset preset, int finest_scale, int patch_stride)
    : impl_(std::make_unique<Impl>(preset, finest_scale, patch_stride)) {}
DenseFlow::~DenseFlow() = default;
DenseFlow::DenseFlow(DenseFlow&&) noexcept = default;
DenseFlow& DenseFlow::operator=(DenseFlow&&) noexcept = default;

const cv::Mat& DenseFlow::compute(const cv::Mat& from, const cv::Mat& to, bool backward) {
  if (from.type() != CV_8UC1 || to.type() != CV_8UC1 || from.size() != to.size() || from.empty()) {
    throw InputError("dense flow: images must be non-empty 8-bit grey images of one size");
  }
  impl_->run(from, to, impl_->forward);
  if (backward) impl_->run(to, from, impl_->backward);
  else impl_->backward.release();
  return impl_->forward;
}

const cv::Mat& DenseFlow::forward() const { return impl_->forward; }
const cv::Mat& DenseFlow::backward() const { return impl_->backward; }

void forward_backward_error(const cv::Mat& forward, const cv::Mat& backward, cv::Mat& err) {
  CV_Assert(forward.type() == CV_32FC2 && backward.type() == CV_32FC2 && forward.size() == backward.size());
  err.create(forward.size(), CV_32F);
  const int rows = forward.rows, cols = forward.cols;
  constexpr float kInf = std::numeric_limits<float>::infinity();
  parallel::for_rows(cv::Range(0, rows), [&](const cv::Range& r) {
    for (int y = r.start; y < r.end; ++y) {
      const auto* f = forward.ptr<cv::Vec2f>(y);
      float* e = err.ptr<float>(y);
      for (int x = 0; x < cols; ++x) {
        const int tx = cvRound(static_cast<float>(x) + f[x][0]), ty = cvRound(static_cast<float>(y) + f[x][1]);
        if (tx < 0 || ty < 0 || tx >= cols || ty >= rows) {
          e[x] = kInf;
          continue;
        }
        const cv::Vec2f& b = backward.at<cv::Vec2f>(ty, tx);
        const float dx = f[x][0] + b[0], dy = f[x][1] + b[1];
        e[x] = std::sqrt(dx * dx + dy * dy);
      }
    }
  });
}

void patch_texture(const cv::Mat& gray, int window, cv::Mat& texture, cv::Mat& scratch) {
  CV_Assert(gray.type() == CV_8UC1 && window >= 1);
  texture.create(gray.size(), CV_32F);
  scratch.create(gray.size(), CV_32F);
  const int rows = gray.rows, cols = gray.cols;
  // |Sobel| / 8 in one pass (two Sobel images and a magnitude were three), borders replicated.
  for (int y = 0; y < rows; ++y) {
    const uchar* up = gray.ptr<uchar>(std::max(y - 1, 0));
    const uchar* c = gray.ptr<uchar>(y);
    const uchar* dn = gray.ptr<uchar>(std::min(y + 1, rows - 1));
    float* s = scratch.ptr<float>(y);
    for (int x = 0; x < cols; ++x) {
      const int l = std::max(x - 1, 0), r = std::min(x + 1, cols - 1);
      const int gx = (up[r] + 2 * c[r] + dn[r]) - (up[l] + 2 * c[l] + dn[l]);
      const int gy = (dn[l] + 2 * dn[x] + dn[r]) - (up[l] + 2 * up[x] + up[r]);
      s[x] = 0.125f * std::sqrt(static_cast<float>(gx * gx + gy * gy));
    }
  }
  cv::blur(scratch, texture, {window, window}, {-1, -1}, cv::BORDER_REPLICATE);
}

void weakest_gradient(const cv::Mat& gray, int window, cv::Mat& gradient, cv::Mat& scratch) {
  CV_Assert(gray.type() == CV_8UC1 && window >= 1);
  // OpenCV's smaller eigenvalue of the box-summed structure tensor scales the 3x3 Sobel
  // derivatives by 1 / (4 window 255): times (255 / 2)^2 it is the mean tensor of Sobel / 8.
  cv::cornerMinEigenVal(gray, scratch, window, 3, cv::BORDER_REPLICATE);
  cv::max(scratch, 0.0, scratch);
  cv::sqrt(scratch, gradient);
  gradient *= 255.0 / 2.0;
}

double flow_magnitude_quantile(const cv::Mat& flow, const cv::Mat& mask, double quantile, double bin,
                               double max_magnitude) {
  CV_Assert(flow.type() == CV_32FC2 && bin > 0 && max_magnitude > bin);
  CV_Assert(mask.empty() || (mask.type() == CV_8UC1 && mask.size() == flow.size()));
  const auto bins = static_cast<std::size_t>(std::ceil(max_magnitude / bin)) + 1;
  thread_local std::vector<long> hist;
  hist.assign(bins, 0);
  long total = 0;
  const auto inv = static_cast<float>(1.0 / bin);
  for (int y = 0; y < flow.rows; ++y) {
    const auto* f = flow.ptr<cv::Vec2f>(y);
    const uchar* m = mask.empty() ? nullptr : mask.ptr<uchar>(y);
    for (int x = 0; x < flow.cols; ++x) {
      if (m && m[x] == 0) continue;
      const float mag = std::sqrt(f[x][0] * f[x][0] + f[x][1] * f[x][1]);
      const auto b = static_cast<std::size_t>(std::min(mag * inv, static_cast<float>(bins - 1)));
      ++hist[b];
      ++total;
    }
  }
  if (total == 0) return 0.0;
  const auto need = static_cast<long>(std::ceil(std::clamp(quantile, 0.0, 1.0) * static_cast<double>(total)));
  long seen = 0;
  for (std::size_t b = 0; b < bins; ++b) {
    seen += hist[b];
    if (seen >= std::max(need, 1L)) return (static_cast<double>(b) + 0.5) * bin;
  }
  return max_magnitude;
}

}  // namespace egotrack
