#include "egotrack/core/types.hpp"

#include <algorithm>

#include "egotrack/core/error.hpp"

namespace egotrack {

int num_params(WarpModelKind model) {
  switch (model) {
    case WarpModelKind::Similarity: return 4;
    case WarpModelKind::Affine: return 6;
    case WarpModelKind::Bilinear: return 8;
    case WarpModelKind::PseudoPerspective: return 10;
    case WarpModelKind::Homography: return 8;
  }
  return 0;
}

Warp Warp::identity(WarpModelKind model) {
  Warp w;
  w.model = model;
  w.params.fill(0.0);
  switch (model) {
    case WarpModelKind::Similarity: w.params[0] = 1; break;
    case WarpModelKind::Affine:
    case WarpModelKind::Homography: w.params[0] = 1; w.params[4] = 1; break;
    case WarpModelKind::Bilinear: w.params[0] = 1; w.params[5] = 1; break;
    case WarpModelKind::PseudoPerspective: w.params[0] = 1; w.params[6] = 1; break;
  }
  w.H_cur_prev = cv::Matx33d::eye();
  return w;
}

cv::Point2d Warp::map(cv::Point2d p) const {
  const auto& a = params;
  const double x = p.x, y = p.y;
  switch (model) {
    case WarpModelKind::Similarity:
      return {a[0] * x - a[1] * y + a[2], a[1] * x + a[0] * y + a[3]};
    case WarpModelKind::Affine:
      return {a[0] * x + a[1] * y + a[2], a[3] * x + a[4] * y + a[5]};
    case WarpModelKind::Bilinear:
      return {a[0] * x + a[1] * y + a[2] + a[3] * x * y, a[4] * x + a[5] * y + a[6] + a[7] * x * y};
    case WarpModelKind::PseudoPerspective:
      return {a[0] * x + a[1] * y + a[2] + a[3] * x * x + a[4] * x * y,
              a[5] * x + a[6] * y + a[7] + a[8] * x * y + a[9] * y * y};
    case WarpModelKind::Homography: {
      const double w = a[6] * x + a[7] * y + 1.0;
      return {(a[0] * x + a[1] * y + a[2]) / w, (a[3] * x + a[4] * y + a[5]) / w};
    }
  }
  return p;
}

double MotionEvidence::window_mean(int x0, int y0, int x1, int y1) const {
  x0 = std::max(x0, 0);
  y0 = std::max(y0, 0);
  x1 = std::min(x1, diff.cols);
  y1 = std::min(y1, diff.rows);
  if (x1 <= x0 || y1 <= y0 || integral.empty()) return 0.0;
  const auto* top = integral.ptr<double>(y0);
  const auto* bottom = integral.ptr<double>(y1);
  const double sum = bottom[x1] - bottom[x0] - top[x1] + top[x0];
  return sum / static_cast<double>((x1 - x0) * (y1 - y0));
}

}  // namespace egotrack
