#pragma once
/// @file plot.hpp
/// Line and bar plots drawn with plain OpenCV (axes, ticks, legend, labels): a small helper
/// of our own, so the report needs no contrib plot module.

#include <string>
#include <vector>

#include <opencv2/core.hpp>

namespace egotrack {

/// One line of a line plot. Points with a non-finite y are gaps.
struct PlotSeries {
  std::string label;
  cv::Scalar color;                 ///< BGR.
  std::vector<cv::Point2d> points;  ///< (x, y), x increasing.
};

/// Axes and canvas of a plot.
struct PlotStyle {
  std::string title, x_label, y_label;
  cv::Size size{640, 360};  ///< Canvas, pixels.
  bool log_y = false;       ///< Logarithmic y axis (values <= 0 are clamped to the lowest decade).
};

/// "Nice" tick values (1, 2, 5 x 10^k steps) covering [lo, hi], about `target` of them.
[[nodiscard]] std::vector<double> nice_ticks(double lo, double hi, int target = 6);

/// Draws a line plot: white canvas, axes with ticks and numbers, axis labels, a title and a
/// legend. Empty series are listed in the legend but draw nothing.
[[nodiscard]] cv::Mat plot_lines(const std::vector<PlotSeries>& series, const PlotStyle& style);

/// Draws grouped bars: one group per entry of `groups` (x axis), one bar per entry of
/// `bars` in each group (legend, colours `colors`), heights values[group][bar]. y from 0.
[[nodiscard]] cv::Mat plot_bars(const std::vector<std::string>& groups, const std::vector<std::string>& bars,
                                const std::vector<cv::Scalar>& colors, const std::vector<std::vector<double>>& values,
                                const PlotStyle& style);

}  // namespace egotrack
