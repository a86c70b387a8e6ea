#pragma once
// Shared helpers for the evidence tests: smooth random texture and a pure-shift ego-motion.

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

}  // namespace egotrack::test
