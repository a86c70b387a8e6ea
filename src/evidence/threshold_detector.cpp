#include "egotrack/evidence/threshold_detector.hpp"

#include <algorithm>
#include <array>
#include <cmath>

#include <fmt/format.h>
#include <opencv2/imgproc.hpp>

#include "egotrack/core/error.hpp"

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
  // Dilating every foreground pixel by a disc of radius d/2 joins exactly the pixels closer than
  // about d: Euclidean clustering in O(pixels) (cv::partition is O(n^2) in the points; DESIGN.md
  // measured 1-20 ms a frame for it in the C++ port of Thoduka et al.'s detector).
  const int d = config_.cluster_distance | 1;
  cluster_kernel_ = cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(d, d));
  gate_kernel_ = cv::getStructuringElement(cv::MORPH_RECT, cv::Size(3, 3));
  const int t = 2 * config_.edge_band - 1;
  edge_tolerance_kernel_ = cv::getStructuringElement(cv::MORPH_RECT, cv::Size(std::max(t, 1), std::max(t, 1)));
}

void ThresholdDetector::prepare(cv::Size size) {
  if (size == size_) return;
  size_ = size;
  foreground_.create(size, CV_8U);
  edge_mask_.create(size, CV_8U);
  edges_.create(size, CV_8U);
  edges_prev_.create(size, CV_8U);
  dilated_.create(size, CV_8U);
  tmp_.create(size, CV_8U);
  labels_.create(size, CV_32S);
  for (cv::Mat* m : {&cur_blur_, &lo_, &hi_, &below_, &above_, &gate_, &gate2_}) m->create(size, CV_8U);
  points_.reserve(static_cast<size_t>(size.area() / 8));
}

double ThresholdDetector::histogram_threshold(const MotionEvidence& ev) {
  // A quantile of I_d from a 256-bin histogram: one pass, no sort (the C++ port of Thoduka et al.'s
  // detector spent 9-37 ms a frame sorting pixels for its percentile, DESIGN.md).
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

void ThresholdDetector::apply_shift_gate(const cv::Mat& W, const cv::Mat& cur_gray) {
  // Misregistration by up to s px moves every background pixel by at most s: cur then lies
  // within the range the warped previous frame takes over such shifts, and that frame within
  // the range of cur. A moving object breaks that on part of its blob (its outline against
  // the background at least); residue of misregistered texture breaks it almost nowhere,
  // whatever its contrast (the edge mask only catches long straight edges). Applied per blob
  // (gate_min_share), not per pixel: a pixel gate also erased textured objects moving by
  // about a pixel over themselves (generator zoom seed 2: TPR 0.96 -> 0.54 with the true
  // warp). Measured on the generator's mixed and rotate sequences, seed 1, whose
  // Fourier-Mellin warps are ~0.5 px off: FDR 0.66 and 0.53 without the gate, 0.03 and 0
  // with it. Erosion / dilation are OpenCV's separable min / max filters.
  const cv::Mat* C = &cur_gray;
  if (config_.gate_blur > 0) {
    cv::GaussianBlur(cur_gray, cur_blur_, cv::Size(config_.gate_blur, config_.gate_blur), 0.0, 0.0,
                     cv::BORDER_REPLICATE);
    C = &cur_blur_;
  }
  // A shift by s <= 1 px, linearly interpolated, takes W(x) at most s of the way to its
  // smallest / largest 8-neighbour: the range is [W - s (W - min), W + s (max - W)].
  const double s = config_.shift_tolerance;
  // gate_ = cur outside that range of W (saturating u8 differences are 0 inside it).
  cv::erode(W, lo_, gate_kernel_);
  cv::dilate(W, hi_, gate_kernel_);
  cv::addWeighted(W, 1.0 - s, lo_, s, 0.0, lo_);
  cv::addWeighted(W, 1.0 - s, hi_, s, 0.0, hi_);
  cv::subtract(*C, hi_, above_);
  cv::subtract(lo_, *C, below_);
  cv::max(above_, below_, gate_);
  // gate2_ = W outside the same range of cur.
  cv::erode(*C, lo_, gate_kernel_);
  cv::dilate(*C, hi_, gate_kernel_);
  cv::addWeighted(*C, 1.0 - s, lo_, s, 0.0, lo_);
  cv::addWeighted(*C, 1.0 - s, hi_, s, 0.0, hi_);
  cv::subtract(W, hi_, above_);
  cv::subtract(lo_, W, below_);
  cv::max(above_, below_, gate2_);
  cv::min(gate_, gate2_, gate_);
  cv::compare(gate_, 0, gate_, cv::CMP_GT);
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
  const bool gated = config_.shift_tolerance > 0 && ev.warped_prev.size() == size_ &&
                     ev.warped_prev.type() == CV_8U && cur.gray.type() == CV_8U;
  if (gated) apply_shift_gate(ev.warped_prev, cur.gray);

  // 2. Edge mask.
  if (config_.edge_mask) {
    if (config_.edge_source == EdgeMaskSource::Frame) {
      cv::Canny(cur.gray, edges_, config_.canny_low, config_.canny_high);
      if (!ev.warped_prev.empty() && ev.warped_prev.size() == edges_.size() && ev.warped_prev.type() == CV_8U) {
        // Only edges found in both frames at the same place (within the tolerance) are
        // registration errors; a moving object's own straight edges (stripes, sides) have moved
        // and must not be masked. Measured on the generator's striped objects (mixed, seed 5):
        // TPR 0.42 masking every straight edge of cur.
        cv::Canny(ev.warped_prev, edges_prev_, config_.canny_low, config_.canny_high);
        cv::dilate(edges_prev_, edges_prev_, edge_tolerance_kernel_);
        cv::bitwise_and(edges_, edges_prev_, edges_);
      }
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
  blobs_.assign(static_cast<size_t>(n), Blob{size_.width, size_.height, -1, -1, 0, 0});
  for (int y = 0; y < size_.height; ++y) {
    const auto* f = foreground_.ptr<std::uint8_t>(y);
    const auto* gt = gated ? gate_.ptr<std::uint8_t>(y) : f;
    const int* lab = labels_.ptr<int>(y);
    for (int x = 0; x < size_.width; ++x) {
      if (!f[x]) continue;
      Blob& b = blobs_[static_cast<size_t>(lab[x])];
      b.unexplained += gt[x] ? 1 : 0;
      b.x0 = std::min(b.x0, x);
      b.y0 = std::min(b.y0, y);
      b.x1 = std::max(b.x1, x);
      b.y1 = std::max(b.y1, y);
      ++b.count;
    }
  }

  // 5. Boxes filtered by size and by fill (Thoduka et al. drop boxes with a low white share).
  const double max_area = config_.max_box_area * size_.area();
  for (int l = 1; l < n; ++l) {
    const Blob& b = blobs_[static_cast<size_t>(l)];
    if (b.count < config_.min_pixels) continue;
    const int w = b.x1 - b.x0 + 1, h = b.y1 - b.y0 + 1;
    if (w < config_.min_box_side || h < config_.min_box_side) continue;
    const double area = static_cast<double>(w) * h;
    if (area > max_area || b.count < config_.min_fill * area) continue;
    // A blob that shifts of up to shift_tolerance px explain almost everywhere is residue of
    // misregistration, not a moving object.
    if (b.unexplained < config_.gate_min_share * b.count) continue;
    boxes.emplace_back(b.x0, b.y0, w, h);
  }
  std::sort(boxes.begin(), boxes.end(), [](const cv::Rect2d& a, const cv::Rect2d& b) { return a.area() > b.area(); });
  return boxes;
}

}  // namespace egotrack
