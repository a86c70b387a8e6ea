#pragma once
// Test images for the registration tests: a corner-rich random texture, a pure known
// shift of it, and a smooth analytic texture that can be sampled under any warp.

#include <cmath>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "egotrack/core/types.hpp"

namespace egotrack::test {

/// Random filled rectangles and circles of random grey, lightly blurred: many corners for
/// KLT and blobs for ORB/SIFT. Deterministic for a seed.
inline cv::Mat random_texture(cv::Size size, unsigned seed = 7, int shapes = 400) {
  cv::RNG rng(seed);
  cv::Mat img(size, CV_8UC1, cv::Scalar(128));
  for (int i = 0; i < shapes; ++i) {
    const cv::Point c(rng.uniform(0, size.width), rng.uniform(0, size.height));
    const int r = rng.uniform(3, 18);
    const cv::Scalar g(rng.uniform(0, 256));
    if (rng.uniform(0, 2)) {
      cv::rectangle(img, cv::Rect(c.x - r, c.y - r / 2, 2 * r, r + 2), g, cv::FILLED);
    } else {
      cv::circle(img, c, r, g, cv::FILLED, cv::LINE_AA);
    }
  }
  cv::GaussianBlur(img, img, cv::Size(3, 3), 0.8);
  return img;
}

inline Frame make_frame(const cv::Mat& gray, int index) {
  Frame f;
  f.index = index;
  f.gray = gray.clone();
  cv::cvtColor(f.gray, f.color, cv::COLOR_GRAY2BGR);
  return f;
}

/// prev and cur with cur(x, y) = prev(x - dx, y - dy): the scene moved by (+dx, +dy), so
/// H_cur_prev must translate by (+dx, +dy). Integer shifts, cropped from one larger image.
inline std::pair<Frame, Frame> shifted_pair(cv::Size size, int dx, int dy, unsigned seed = 7) {
  const int m = 2 * (std::abs(dx) + std::abs(dy)) + 4;
  const cv::Mat big = random_texture(size + cv::Size(2 * m, 2 * m), seed, 600);
  const cv::Mat prev = big(cv::Rect(m, m, size.width, size.height));
  const cv::Mat cur = big(cv::Rect(m - dx, m - dy, size.width, size.height));
  return {make_frame(prev, 1), make_frame(cur, 2)};
}

/// A smooth analytic texture in [0, 255]: a sum of oriented sinusoids, smooth enough that
/// bilinear interpolation of its samples is accurate to well under a grey level.
inline double smooth_texture(double x, double y) {
  return 128 + 40 * std::sin(0.21 * x + 0.05 * y) + 35 * std::cos(0.07 * x - 0.19 * y + 1.0) +
         25 * std::sin(0.13 * x + 0.17 * y + 2.0);
}

/// img(p) = smooth_texture(f(p)) for p on the pixel grid, as CV_32F.
template <class F>
cv::Mat sample_texture(cv::Size size, F&& f) {
  cv::Mat img(size, CV_32FC1);
  for (int y = 0; y < size.height; ++y) {
    for (int x = 0; x < size.width; ++x) {
      const cv::Point2d p = f(cv::Point2d(x, y));
      img.at<float>(y, x) = static_cast<float>(smooth_texture(p.x, p.y));
    }
  }
  return img;
}

}  // namespace egotrack::test
