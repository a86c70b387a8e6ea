#include "egotrack/evaluation/plot.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>

#include <fmt/format.h>
#include <opencv2/imgproc.hpp>

namespace egotrack {

std::vector<double> nice_ticks(double lo, double hi, int target) {
  if (!std::isfinite(lo) || !std::isfinite(hi)) return {};
  if (hi < lo) std::swap(lo, hi);
  if (hi - lo < 1e-12) {
    lo -= 0.5;
    hi += 0.5;
  }
  const double raw = (hi - lo) / std::max(1, target);
  const double mag = std::pow(10.0, std::floor(std::log10(raw)));
  double step = mag;
  for (double m : {1.0, 2.0, 5.0, 10.0}) {
    step = m * mag;
    if (step >= raw) break;
  }
  std::vector<double> out;
  const double first = std::ceil(lo / step - 1e-9) * step;
  for (double v = first; v <= hi + step * 1e-9; v += step) out.push_back(std::abs(v) < step * 1e-9 ? 0.0 : v);
  return out;
}

namespace {

constexpr int kFont = cv::FONT_HERSHEY_SIMPLEX;
constexpr double kFontScale = 0.42;
const cv::Scalar kInk{40, 40, 40};
const cv::Scalar kGrid{225, 225, 225};

cv::Size text_size(const std::string& text, double scale = kFontScale) {
  int baseline = 0;
  return cv::getTextSize(text, kFont, scale, 1, &baseline);
}

void put(cv::Mat& img, const std::string& text, cv::Point org, double scale = kFontScale,
         const cv::Scalar& color = kInk) {
  cv::putText(img, text, org, kFont, scale, color, 1, cv::LINE_AA);
}

std::string tick_label(double v, double step) {
  const int decimals = step >= 1 ? 0 : static_cast<int>(std::ceil(-std::log10(step) - 1e-9));
  return fmt::format("{:.{}f}", v, std::max(0, decimals));
}

/// The drawing area and the data-to-pixel transform of one plot.
struct Frame2D {
  cv::Rect area;
  double x0 = 0, x1 = 1, y0 = 0, y1 = 1;
  bool log_y = false;
  [[nodiscard]] double ty(double y) const { return log_y ? std::log10(y) : y; }
  [[nodiscard]] cv::Point2d px(double x, double y) const {
    const double u = (x - x0) / (x1 - x0), v = (ty(y) - y0) / (y1 - y0);
    return {area.x + u * area.width, area.y + area.height - v * area.height};
  }
};

/// Canvas, title, y label (rotated) and x label; returns the canvas.
cv::Mat canvas(const PlotStyle& style) {
  cv::Mat img(style.size, CV_8UC3, cv::Scalar(255, 255, 255));
  const auto ts = text_size(style.title, 0.5);
  put(img, style.title, {(style.size.width - ts.width) / 2, 20}, 0.5);
  return img;
}

void draw_y_label(cv::Mat& img, const std::string& label, const cv::Rect& area) {
  // Rotated text: draw into a strip and rotate it by 90 degrees.
  const auto ts = text_size(label);
  cv::Mat strip(ts.height + 8, ts.width + 4, CV_8UC3, cv::Scalar(255, 255, 255));
  put(strip, label, {2, ts.height + 2});
  cv::Mat rotated;
  cv::rotate(strip, rotated, cv::ROTATE_90_COUNTERCLOCKWISE);
  const int x = 4, y = area.y + (area.height - rotated.rows) / 2;
  if (y >= 0 && y + rotated.rows <= img.rows && x + rotated.cols <= img.cols) {
    rotated.copyTo(img(cv::Rect(x, y, rotated.cols, rotated.rows)));
  }
}

void draw_axes(cv::Mat& img, const Frame2D& f, const std::vector<double>& xticks, const std::vector<double>& yticks,
               double xstep, double ystep, const PlotStyle& style) {
  for (double y : yticks) {
    const auto p = f.px(f.x0, y);
    cv::line(img, {f.area.x, static_cast<int>(std::lround(p.y))}, {f.area.x + f.area.width, static_cast<int>(std::lround(p.y))},
             kGrid, 1);
    const std::string t = f.log_y ? tick_label(y, y) : tick_label(y, ystep);
    const auto ts = text_size(t);
    put(img, t, {f.area.x - 6 - ts.width, static_cast<int>(std::lround(p.y)) + ts.height / 2});
  }
  for (double x : xticks) {
    const auto p = f.px(x, f.log_y ? std::pow(10.0, f.y0) : f.y0);
    const int xi = static_cast<int>(std::lround(p.x));
    cv::line(img, {xi, f.area.y + f.area.height}, {xi, f.area.y + f.area.height + 4}, kInk, 1);
    const std::string t = tick_label(x, xstep);
    const auto ts = text_size(t);
    put(img, t, {xi - ts.width / 2, f.area.y + f.area.height + 8 + ts.height});
  }
  cv::rectangle(img, f.area, kInk, 1);
  const auto xs = text_size(style.x_label);
  put(img, style.x_label, {f.area.x + (f.area.width - xs.width) / 2, img.rows - 8});
  draw_y_label(img, style.y_label, f.area);
}

/// Legend box in the right margin: colour swatch + label per entry.
void draw_legend(cv::Mat& img, const std::vector<std::pair<std::string, cv::Scalar>>& entries, int x, int y) {
  int row = 0;
  for (const auto& [text, color] : entries) {
    const int yy = y + row * 18;
    cv::rectangle(img, {x, yy - 9}, {x + 16, yy + 1}, color, cv::FILLED);
    put(img, text, {x + 22, yy});
    ++row;
  }
}

int legend_width(const std::vector<std::string>& labels) {
  int w = 0;
  for (const auto& l : labels) w = std::max(w, text_size(l).width);
  return w + 22 + 12;
}

}  // namespace

cv::Mat plot_lines(const std::vector<PlotSeries>& series, const PlotStyle& style) {
  cv::Mat img = canvas(style);
  std::vector<std::string> labels;
  for (const auto& s : series) labels.push_back(s.label);
  const int lw = legend_width(labels);
  Frame2D f;
  f.log_y = style.log_y;
  f.area = cv::Rect(62, 32, std::max(50, style.size.width - 62 - lw - 10), std::max(50, style.size.height - 32 - 46));

  double xmin = std::numeric_limits<double>::infinity(), xmax = -xmin, ymin = xmin, ymax = -xmin;
  for (const auto& s : series) {
    for (const auto& p : s.points) {
      if (!std::isfinite(p.y) || !std::isfinite(p.x)) continue;
      xmin = std::min(xmin, p.x);
      xmax = std::max(xmax, p.x);
      if (style.log_y && p.y <= 0) continue;
      ymin = std::min(ymin, p.y);
      ymax = std::max(ymax, p.y);
    }
  }
  if (!std::isfinite(xmin)) xmin = 0, xmax = 1;
  if (!std::isfinite(ymin)) ymin = style.log_y ? 0.1 : 0.0, ymax = style.log_y ? 1.0 : 1.0;

  std::vector<double> xticks = nice_ticks(xmin, xmax, 8), yticks;
  const double xstep = xticks.size() > 1 ? xticks[1] - xticks[0] : 1.0;
  double ystep = 1.0;
  f.x0 = xmin;
  f.x1 = xmax > xmin ? xmax : xmin + 1;
  if (style.log_y) {
    // Whole decades, at least one, the lowest no smaller than 1e-3.
    const double lo = std::max(-3.0, std::floor(std::log10(ymin))), hi = std::max(lo + 1, std::ceil(std::log10(ymax)));
    f.y0 = lo;
    f.y1 = hi;
    for (double d = lo; d <= hi + 1e-9; d += 1) yticks.push_back(std::pow(10.0, d));
  } else {
    ymin = std::min(0.0, ymin);
    yticks = nice_ticks(ymin, ymax, 6);
    ystep = yticks.size() > 1 ? yticks[1] - yticks[0] : 1.0;
    f.y0 = std::floor(ymin / ystep + 1e-9) * ystep;
    f.y1 = std::max(f.y0 + ystep, std::ceil(ymax / ystep - 1e-9) * ystep);
    if (yticks.empty() || yticks.back() < f.y1 - 1e-9 * ystep) yticks.push_back(f.y1);
  }
  draw_axes(img, f, xticks, yticks, xstep, ystep, style);

  const double ylow = style.log_y ? std::pow(10.0, f.y0) : f.y0;
  std::vector<std::pair<std::string, cv::Scalar>> legend;
  for (const auto& s : series) {
    legend.emplace_back(s.label, s.color);
    std::vector<cv::Point> run;
    auto flush = [&] {
      // Aliased lines: the PNGs stay about a third smaller, and at 2 px they read as well.
      if (run.size() >= 2) cv::polylines(img, run, false, s.color, 2, cv::LINE_8);
      if (run.size() == 1) cv::circle(img, run[0], 2, s.color, cv::FILLED, cv::LINE_8);
      run.clear();
    };
    for (const auto& p : s.points) {
      if (!std::isfinite(p.y)) {
        flush();
        continue;
      }
      const double y = std::clamp(style.log_y && p.y <= 0 ? ylow : p.y, ylow, style.log_y ? std::pow(10.0, f.y1) : f.y1);
      const auto q = f.px(p.x, y);
      run.emplace_back(static_cast<int>(std::lround(q.x)), static_cast<int>(std::lround(q.y)));
    }
    flush();
  }
  draw_legend(img, legend, f.area.x + f.area.width + 10, f.area.y + 12);
  return img;
}

cv::Mat plot_bars(const std::vector<std::string>& groups, const std::vector<std::string>& bars,
                  const std::vector<cv::Scalar>& colors, const std::vector<std::vector<double>>& values,
                  const PlotStyle& style) {
  cv::Mat img = canvas(style);
  const int lw = legend_width(bars);
  Frame2D f;
  f.area = cv::Rect(62, 32, std::max(50, style.size.width - 62 - lw - 10), std::max(50, style.size.height - 32 - 56));
  double ymax = 0;
  for (const auto& g : values) {
    for (double v : g) {
      if (std::isfinite(v)) ymax = std::max(ymax, v);
    }
  }
  auto yticks = nice_ticks(0.0, ymax > 0 ? ymax : 1.0, 5);
  const double ystep = yticks.size() > 1 ? yticks[1] - yticks[0] : 1.0;
  f.x0 = 0;
  f.x1 = std::max<double>(1, static_cast<double>(groups.size()));
  f.y0 = 0;
  f.y1 = std::max(ystep, std::ceil((ymax > 0 ? ymax : 1.0) / ystep - 1e-9) * ystep);
  if (yticks.empty() || yticks.back() < f.y1 - 1e-9 * ystep) yticks.push_back(f.y1);
  // Group labels replace x ticks: draw the axes without x ticks, then the labels.
  PlotStyle axes_style = style;
  draw_axes(img, f, {}, yticks, 1.0, ystep, axes_style);
  const double group_w = static_cast<double>(f.area.width) / f.x1;
  const int nb = std::max<int>(1, static_cast<int>(bars.size()));
  const double bar_w = group_w * 0.8 / nb;
  for (std::size_t g = 0; g < groups.size(); ++g) {
    const double gx = f.area.x + g * group_w + group_w * 0.1;
    for (int b = 0; b < nb && g < values.size() && b < static_cast<int>(values[g].size()); ++b) {
      const double v = values[g][b];
      if (!std::isfinite(v)) continue;
      const int x0 = static_cast<int>(std::lround(gx + b * bar_w)), x1 = static_cast<int>(std::lround(gx + (b + 1) * bar_w)) - 2;
      const int y = static_cast<int>(std::lround(f.px(0, std::clamp(v, 0.0, f.y1)).y));
      cv::rectangle(img, {x0, y}, {x1, f.area.y + f.area.height - 1},
                    b < static_cast<int>(colors.size()) ? colors[b] : kInk, cv::FILLED);
      const std::string t = fmt::format("{:.2f}", v);
      const auto ts = text_size(t, 0.32);
      if (ts.width <= x1 - x0 + 8) put(img, t, {(x0 + x1 - ts.width) / 2, y - 3}, 0.32);
    }
    // Label in up to two lines, split at " + " so long method names fit under their group.
    const std::string& name = groups[g];
    const auto plus = name.find(" + ");
    const std::string l1 = plus == std::string::npos ? name : name.substr(0, plus);
    const std::string l2 = plus == std::string::npos ? "" : name.substr(plus + 1);
    const int cx = static_cast<int>(std::lround(f.area.x + (g + 0.5) * group_w));
    const int ybase = f.area.y + f.area.height + 16;
    // Shrink the label until it fits its group, so neighbouring labels never overlap.
    double scale = kFontScale;
    while (scale > 0.25 && std::max(text_size(l1, scale).width, text_size(l2, scale).width) > group_w - 4) scale -= 0.02;
    put(img, l1, {cx - text_size(l1, scale).width / 2, ybase}, scale);
    if (!l2.empty()) put(img, l2, {cx - text_size(l2, scale).width / 2, ybase + 15}, scale);
  }
  std::vector<std::pair<std::string, cv::Scalar>> legend;
  for (std::size_t b = 0; b < bars.size(); ++b) legend.emplace_back(bars[b], b < colors.size() ? colors[b] : kInk);
  draw_legend(img, legend, f.area.x + f.area.width + 10, f.area.y + 12);
  return img;
}

}  // namespace egotrack
