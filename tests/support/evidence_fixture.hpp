#pragma once
// Shared helpers for the evidence tests: smooth random texture and a pure-shift ego-motion.

#include <algorithm>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "egotrack/core/types.hpp"

namespace egotrack::test {

/// Uniform noise (fixed seed) blurred by `sigma` and stretched to [lo, hi]: texture whose
/// strength and grain the caller picks (a weakly textured body: a narrow range, a large sigma).
inline cv::Mat smooth_texture(cv::Size size, unsigned seed, double sigma, double lo, double hi) {
  cv::Mat noise(size, CV_8U), out;
  cv::RNG rng(seed);
  rng.fill(noise, cv::RNG::UNIFORM, 0, 256);
  cv::GaussianBlur(noise, out, {0, 0}, sigma);
  cv::normalize(out, out, lo, hi, cv::NORM_MINMAX);
  return out;
}

/// A trusted affine ego-motion that shifts the previous frame by (dx, dy).
inline EgoMotion shift(double dx, double dy) {
  EgoMotion e;
  e.ok = true;
  e.warp.model = WarpModelKind::Affine;
  e.warp.params = {1, 0, dx, 0, 1, dy, 0, 0, 0, 0};
  e.warp.H_cur_prev = cv::Matx33d(1, 0, dx, 0, 1, dy, 0, 0, 1);
  return e;
}

/// Share of `body`'s pixels whose evidence exceeds the 99th percentile of the evidence in R
/// away from it (8 px around the body excluded): how much of a body a model fills.
inline double filled_share(const MotionEvidence& ev, const cv::Rect& body) {
  std::vector<float> bg;
  const cv::Rect grown(body.x - 8, body.y - 8, body.width + 16, body.height + 16);
  for (int y = 0; y < ev.diff.rows; ++y) {
    for (int x = 0; x < ev.diff.cols; ++x) {
      if (ev.valid.at<uchar>(y, x) != 0 && !grown.contains({x, y})) bg.push_back(ev.diff.at<float>(y, x));
    }
  }
  std::sort(bg.begin(), bg.end());
  const float p99 = bg[bg.size() * 99 / 100];
  int above = 0;
  for (int y = body.y; y < body.y + body.height; ++y) {
    for (int x = body.x; x < body.x + body.width; ++x) above += ev.diff.at<float>(y, x) > p99;
  }
  return static_cast<double>(above) / body.area();
}

}  // namespace egotrack::test
