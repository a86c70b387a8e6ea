#include "egotrack/detection.hpp"

#include <algorithm>
#include <array>
#include <cmath>

#include <fmt/format.h>
#include <opencv2/imgproc.hpp>

#include "egotrack/error.hpp"

namespace egotrack {
namespace {

constexpr int kBins = 256;

cv::Mat square_kernel(int side) {
  return side > 0 ? cv::getStructuringElement(cv::MORPH_RECT, cv::Size(side, side)) : cv::Mat();
}

}  // namespace

ThresholdDetector::ThresholdDetector(const DetectionConfig& config) : config_(config) {
  validate(config_);
  histogram_.assign(kBins, 0);
  open_kernel_ = square_kernel(config_.open_size);
  close_kernel_ = square_kernel(config_.close_size);
  // Dilating every foreground pixel by a disc of radius d/2 joins exactly the pixels closer
  // than about d: Euclidean clustering in O(pixels) (cv::partition is O(n^2) in the points;
  // DESIGN.md measured 1-20 ms a frame for it in seed 000's port).
  const int d = config_.cluster_distance | 1;
  cluster_kernel_ = cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(d, d));
}

void ThresholdDetector::prepare(cv::Size size) {
  if (size == size_) return;
  size_ = size;
  foreground_.create(size, CV_8U);
  edge_mask_.create(size, CV_8U);
  edges_.create(size, CV_8U);
  dilated_.create(size, CV_8U);
  tmp_.create(size, CV_8U);
  labels_.create(size, CV_32S);
  points_.reserve(static_cast<size_t>(size.area() / 8));
}

double ThresholdDetector::histogram_threshold(const MotionEvidence& ev) {
  // A quantile of I_d from a 256-bin histogram: one pass, no sort (seed 000's port spent
  // 9-37 ms a frame sorting pixels for its percentile, DESIGN.md).
  if (config_.noise_factor <= 0.0) return config_.threshold;
  std::fill(histogram_.begin(), histogram_.end(), 0);
  long total = 0;
  const bool has_valid = !ev.valid.empty();
  for (int y = 0; y < ev.diff.rows; ++y) {
    const auto* d = ev.diff.ptr<float>(y);
    const auto* v = has_valid ? ev.valid.ptr<std::uint8_t>(y) : nullptr;
    for (int x = 0; x < ev.diff.cols; ++x) {
      if (v && !v[x]) continue;
      const int bin = std::clamp(static_cast<int>(d[x] * kBins), 0, kBins - 1);
      ++histogram_[static_cast<size_t>(bin)];
      ++total;
    }
  }
  if (total == 0) return config_.threshold;
  const double target = config_.quantile * static_cast<double>(total);
  long cumulative = 0;
  int bin = 0;
  for (; bin < kBins; ++bin) {
    cumulative += histogram_[static_cast<size_t>(bin)];
    if (static_cast<double>(cumulative) >= target) break;
  }
  const double q = (std::min(bin, kBins - 1) + 0.5) / kBins;
  return std::max(config_.threshold, std::min(0.99, config_.noise_factor * q));
}

void ThresholdDetector::build_edge_mask(const cv::Mat& source, bool source_is_edges) {
  edge_mask_.setTo(0);
  const int n = cv::connectedComponentsWithStats(source, labels_, stats_, centroids_, 8, CV_32S);
  offsets_.assign(static_cast<size_t>(n) + 1, 0);
  fill_.assign(static_cast<size_t>(n), -1);
  // Candidates: segments whose bounding box is long enough to hold a long straight edge.
  int total = 0;
  for (int l = 1; l < n; ++l) {
    const int* st = stats_.ptr<int>(l);
    if (std::hypot(st[cv::CC_STAT_WIDTH], st[cv::CC_STAT_HEIGHT]) >= config_.edge_min_length) {
      fill_[static_cast<size_t>(l)] = 0;
      offsets_[static_cast<size_t>(l)] = total;
      total += st[cv::CC_STAT_AREA];
    }
  }
  if (total == 0) return;
  points_.resize(static_cast<size_t>(total));
  for (int y = 0; y < labels_.rows; ++y) {
    const int* lab = labels_.ptr<int>(y);
    for (int x = 0; x < labels_.cols; ++x) {
      const int l = lab[x];
      if (l == 0 || fill_[static_cast<size_t>(l)] < 0) continue;
      points_[static_cast<size_t>(offsets_[static_cast<size_t>(l)] + fill_[static_cast<size_t>(l)]++)] = {x, y};
    }
  }
  for (int l = 1; l < n; ++l) {
    const int count = fill_[static_cast<size_t>(l)];
    if (count < 2) continue;
    const cv::Mat pts(count, 1, CV_32SC2, &points_[static_cast<size_t>(offsets_[static_cast<size_t>(l)])]);
    const cv::RotatedRect rr = cv::minAreaRect(pts);
    // Pixel centres span one pixel less than the pixels do.
    const double len = std::max(rr.size.width, rr.size.height) + 1.0;
    const double wid = std::min(rr.size.width, rr.size.height) + 1.0;
    if (len < config_.edge_min_length || len / wid < config_.edge_aspect) continue;
    // A straight edge: mask its oriented rectangle, widened by the band on each side (the
    // misregistration that lights it up in I_d is a few pixels wide). For a foreground blob
    // (Threshold source) the rectangle is the blob itself.
    const float grow = static_cast<float>(source_is_edges ? 2 * config_.edge_band + 1 : 2 * config_.edge_band);
    const cv::RotatedRect wide(rr.center, cv::Size2f(rr.size.width + grow, rr.size.height + grow), rr.angle);
    std::array<cv::Point2f, 4> corners;
    wide.points(corners.data());
    std::array<cv::Point, 4> poly;
    for (size_t k = 0; k < 4; ++k) poly[k] = {cvRound(corners[k].x), cvRound(corners[k].y)};
    cv::fillConvexPoly(edge_mask_, poly.data(), 4, cv::Scalar(255));
  }
}

std::vector<cv::Rect2d> ThresholdDetector::detect(const MotionEvidence& ev, const Frame& cur) {
  if (ev.diff.type() != CV_32F || ev.diff.size() != cur.gray.size() ||
      (!ev.valid.empty() && (ev.valid.type() != CV_8U || ev.valid.size() != ev.diff.size()))) {
    throw InputError(fmt::format("detect: evidence of frame {} ({}x{}, type {}) does not match frame {} ({}x{})",
                                 ev.frame, ev.diff.cols, ev.diff.rows, ev.diff.type(), cur.index, cur.gray.cols,
                                 cur.gray.rows));
  }
  std::vector<cv::Rect2d> boxes;
  if (!ev.trusted || ev.diff.empty()) return boxes;
  prepare(ev.diff.size());

  // 1. Threshold.
  threshold_ = histogram_threshold(ev);
  cv::compare(ev.diff, threshold_, foreground_, cv::CMP_GT);
  if (!ev.valid.empty()) cv::bitwise_and(foreground_, ev.valid, foreground_);

  // 2. Edge mask.
  if (config_.edge_mask) {
    if (config_.edge_source == EdgeMaskSource::Frame) {
      cv::Canny(cur.gray, edges_, config_.canny_low, config_.canny_high);
      build_edge_mask(edges_, true);
    } else {
      build_edge_mask(foreground_, false);
    }
    cv::subtract(foreground_, edge_mask_, foreground_);  // saturates: 255 - 255 = 0
  } else {
    edge_mask_.setTo(0);
  }

  // 3. Morphology: close first (a textured object moving over itself leaves thin, broken
  // difference lines that an opening would erase: measured on the generator's sequences,
  // TPR 0.33 -> 0.97 for mixed camera motion), then open to drop isolated speckle.
  if (!close_kernel_.empty()) cv::morphologyEx(foreground_, foreground_, cv::MORPH_CLOSE, close_kernel_);
  if (!open_kernel_.empty()) cv::morphologyEx(foreground_, foreground_, cv::MORPH_OPEN, open_kernel_);

  // 4. Clustering: connected components of the dilated foreground; each blob's box and
  // pixel count come from the undilated foreground, so the dilation does not grow boxes.
  cv::dilate(foreground_, dilated_, cluster_kernel_);
  const int n = cv::connectedComponentsWithStats(dilated_, labels_, stats_, centroids_, 8, CV_32S);
  blobs_.assign(static_cast<size_t>(n), Blob{size_.width, size_.height, -1, -1, 0});
  for (int y = 0; y < size_.height; ++y) {
    const auto* f = foreground_.ptr<std::uint8_t>(y);
    const int* lab = labels_.ptr<int>(y);
    for (int x = 0; x < size_.width; ++x) {
      if (!f[x]) continue;
      Blob& b = blobs_[static_cast<size_t>(lab[x])];
      b.x0 = std::min(b.x0, x);
      b.y0 = std::min(b.y0, y);
      b.x1 = std::max(b.x1, x);
      b.y1 = std::max(b.y1, y);
      ++b.count;
    }
  }

  // 5. Boxes filtered by size and by fill (seed 000 drops boxes with a low white share).
  const double max_area = config_.max_box_area * size_.area();
  for (int l = 1; l < n; ++l) {
    const Blob& b = blobs_[static_cast<size_t>(l)];
    if (b.count < config_.min_pixels) continue;
    const int w = b.x1 - b.x0 + 1, h = b.y1 - b.y0 + 1;
    if (w < config_.min_box_side || h < config_.min_box_side) continue;
    const double area = static_cast<double>(w) * h;
    if (area > max_area || b.count < config_.min_fill * area) continue;
    boxes.emplace_back(b.x0, b.y0, w, h);
  }
  std::sort(boxes.begin(), boxes.end(), [](const cv::Rect2d& a, const cv::Rect2d& b) { return a.area() > b.area(); });
  return boxes;
}

}  // namespace egotrack
