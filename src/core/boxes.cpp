#include "egotrack/core/boxes.hpp"

#include <algorithm>

namespace egotrack {

double box_area(const cv::Rect2d& r) { return r.width > 0.0 && r.height > 0.0 ? r.width * r.height : 0.0; }

double intersection_area(const cv::Rect2d& a, const cv::Rect2d& b) {
  const double w = std::min(a.x + a.width, b.x + b.width) - std::max(a.x, b.x);
  const double h = std::min(a.y + a.height, b.y + b.height) - std::max(a.y, b.y);
  return w > 0.0 && h > 0.0 ? w * h : 0.0;
}

double iou(const cv::Rect2d& a, const cv::Rect2d& b) {
  const double inter = intersection_area(a, b);
  const double uni = box_area(a) + box_area(b) - inter;
  return uni > 0.0 ? inter / uni : 0.0;
}

}  // namespace egotrack
