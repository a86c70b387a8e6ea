#pragma once
/// @file boxes.hpp
/// Overlap of boxes (cv::Rect2d, pixels), the one definition the track manager's gate and the
/// evaluation's matching share, so a pair that overlaps for one overlaps the same for the other.

#include <opencv2/core.hpp>

namespace egotrack {

/// Area of a box; 0 for a box with no positive width or height.
[[nodiscard]] double box_area(const cv::Rect2d& box);

/// Area of the intersection of two boxes; 0 when they do not overlap.
[[nodiscard]] double intersection_area(const cv::Rect2d& a, const cv::Rect2d& b);

/// Intersection over union of two boxes; 0 when the union is empty.
[[nodiscard]] double iou(const cv::Rect2d& a, const cv::Rect2d& b);

}  // namespace egotrack
