#include "egotrack/evidence/background_evidence.hpp"

#include <algorithm>
#include <cmath>
#include <string>
#include <utility>

#include <opencv2/imgproc.hpp>

#include "egotrack/core/error.hpp"
#include "egotrack/core/warp.hpp"

namespace egotrack {
namespace {

// One cell's Gaussian as stored: channels of a CV_32FC3 grid.
enum Channel { kMean = 0, kVar = 1, kAge = 2 };

}  // namespace

struct BackgroundEvidence::Impl {
  BackgroundEvidenceConfig config;
  CompensationConfig compensation;
  WarpImager pixel_imager, grid_imager;
  MotionEvidence evidence;
  // Per cell: the two models (mean, variance, age), and this frame's cell mean, lowest and
  // highest grey level. All reused once the size is fixed.
  cv::Mat apparent, candidate, moments, warped, grid_valid;
  cv::Mat cell_mean, cell_lo, cell_hi;
  cv::Mat mean_grid, std_grid, old_grid, mean_px, std_px, old_px;
  cv::Mat source_mask, erode_kernel, raw8, view;
  cv::Size frame_size, grid_size;
  int last_index = -1;
  float init_var = 0, min_var = 0;

  Impl(const BackgroundEvidenceConfig& c, const CompensationConfig& comp)
      : config((validate(c), c)), compensation((validate(comp), comp)) {
    if (compensation.margin > 0) {
      const int side = 2 * compensation.margin + 1;
      erode_kernel = cv::getStructuringElement(cv::MORPH_RECT, {side, side});
    }
    init_var = static_cast<float>(config.init_std * config.init_std);
    min_var = static_cast<float>(config.min_std * config.min_std);
    evidence.model = "background";
  }

  void reset() { last_index = -1, apparent.release(), candidate.release(); }

  // Mean, lowest and highest grey level of every cell (partial cells at the right and bottom
  // border use the pixels they have).
  void cell_stats(const cv::Mat& gray) {
    const int n = config.cell;
    for (int gy = 0; gy < grid_size.height; ++gy) {
      float* m = cell_mean.ptr<float>(gy);
      float* lo = cell_lo.ptr<float>(gy);
      float* hi = cell_hi.ptr<float>(gy);
      const int y0 = gy * n, y1 = std::min(gray.rows, y0 + n);
      for (int gx = 0; gx < grid_size.width; ++gx) {
        const int x0 = gx * n, x1 = std::min(gray.cols, x0 + n);
        int sum = 0, a = 255, b = 0;
        for (int y = y0; y < y1; ++y) {
          const uchar* p = gray.ptr<uchar>(y);
          for (int x = x0; x < x1; ++x) sum += p[x], a = std::min<int>(a, p[x]), b = std::max<int>(b, p[x]);
        }
        m[gx] = static_cast<float>(sum) / static_cast<float>((y1 - y0) * (x1 - x0));
        lo[gx] = static_cast<float>(a), hi[gx] = static_cast<float>(b);
      }
    }
  }

  // Both models restart at the cells of `gray` (the apparent one as if seen once).
  void start(const cv::Mat& gray) {
    cell_stats(gray);
    for (int gy = 0; gy < grid_size.height; ++gy) {
      const float* m = cell_mean.ptr<float>(gy);
      auto* a = apparent.ptr<cv::Vec3f>(gy);
      auto* c = candidate.ptr<cv::Vec3f>(gy);
      for (int gx = 0; gx < grid_size.width; ++gx) a[gx] = {m[gx], init_var, 1.0f}, c[gx] = {m[gx], init_var, 0.0f};
    }
  }

  // Carries one model from the previous frame's cells to the current frame's: mean, second
  // moment and age are interpolated bilinearly between the cells a cell's centre comes from
  // (fastMCD's mixing of the overlapped cells), so the variance takes in the spread of the
  // means it mixes. Cells whose source is outside the previous frame are marked age -1.
  // The grid warp is the pixel warp scaled by 1 / cell; between pixel centres and cell
  // centres that leaves an offset of (cell - 1) / 2 pixels times (A - I), A the warp's linear
  // part: 0.03 px for a 1 degree rotation with cells of 4, well below the cell.
  void carry(cv::Mat& model, const Warp& grid_warp) {
    moments.create(grid_size, CV_32FC3);
    for (int gy = 0; gy < grid_size.height; ++gy) {
      const auto* s = model.ptr<cv::Vec3f>(gy);
      auto* d = moments.ptr<cv::Vec3f>(gy);
      for (int gx = 0; gx < grid_size.width; ++gx) d[gx] = {s[gx][kMean], s[gx][kVar] + s[gx][kMean] * s[gx][kMean], s[gx][kAge]};
    }
    grid_imager.warp(moments, grid_warp, warped, &grid_valid);
    for (int gy = 0; gy < grid_size.height; ++gy) {
      const auto* s = warped.ptr<cv::Vec3f>(gy);
      const uchar* v = grid_valid.ptr<uchar>(gy);
      auto* d = model.ptr<cv::Vec3f>(gy);
      for (int gx = 0; gx < grid_size.width; ++gx) {
        const float mean = s[gx][0];
        d[gx] = v[gx] != 0 ? cv::Vec3f{mean, std::max(min_var, s[gx][1] - mean * mean), s[gx][2]}
                           : cv::Vec3f{0.0f, init_var, -1.0f};
      }
    }
  }

  // fastMCD's update of one cell by its mean m and grey range [lo, hi]: the model weighted by
  // its age (capped), the variance by the cell's largest squared deviation from the new mean.
  // Both ages stop at max_age, so a candidate that has been seen that long takes over (the
  // swap in update() is on >=): a stopped object is absorbed after about max_age frames.
  void learn(cv::Vec3f& g, float m, float lo, float hi) const {
    const float age = g[kAge];
    const float mean = (age * g[kMean] + m) / (age + 1.0f);
    const float dev = std::max(hi - mean, mean - lo);
    g[kMean] = mean;
    g[kVar] = std::max(min_var, (age * g[kVar] + dev * dev) / (age + 1.0f));
    g[kAge] = std::min(age + 1.0f, static_cast<float>(config.max_age));
  }

  void update() {
    const auto match2 = static_cast<float>(config.match_sigma * config.match_sigma);
    for (int gy = 0; gy < grid_size.height; ++gy) {
      const float* m = cell_mean.ptr<float>(gy);
      const float* lo = cell_lo.ptr<float>(gy);
      const float* hi = cell_hi.ptr<float>(gy);
      auto* a = apparent.ptr<cv::Vec3f>(gy);
      auto* c = candidate.ptr<cv::Vec3f>(gy);
      for (int gx = 0; gx < grid_size.width; ++gx) {
        const cv::Vec3f fresh{m[gx], init_var, 0.0f};
        if (a[gx][kAge] < 0.0f) a[gx] = fresh, c[gx] = fresh;  // newly seen: start fresh
        const float da = m[gx] - a[gx][kMean], dc = m[gx] - c[gx][kMean];
        if (a[gx][kAge] == 0.0f || da * da < match2 * a[gx][kVar]) {
          learn(a[gx], m[gx], lo[gx], hi[gx]);
        } else if (c[gx][kAge] >= 0.0f && dc * dc < match2 * c[gx][kVar]) {
          learn(c[gx], m[gx], lo[gx], hi[gx]);
        } else {
          c[gx] = fresh;
          learn(c[gx], m[gx], lo[gx], hi[gx]);
        }
        if (c[gx][kAge] >= a[gx][kAge]) std::swap(a[gx], c[gx]), c[gx] = fresh;
      }
    }
  }

  void allocate(cv::Size size) {
    frame_size = size;
    const int n = config.cell;
    grid_size = {(size.width + n - 1) / n, (size.height + n - 1) / n};
    apparent.create(grid_size, CV_32FC3), candidate.create(grid_size, CV_32FC3);
    cell_mean.create(grid_size, CV_32F), cell_lo.create(grid_size, CV_32F), cell_hi.create(grid_size, CV_32F);
    mean_grid.create(grid_size, CV_32F), std_grid.create(grid_size, CV_32F), old_grid.create(grid_size, CV_8U);
    last_index = -1;
  }

  const MotionEvidence& compute(const Frame& prev, const Frame& cur, const EgoMotion& ego) {
    if (prev.empty() || cur.empty()) throw InputError("background evidence: empty frame");
    if (prev.size() != cur.size()) {
      throw InputError("background evidence: frame " + std::to_string(cur.index) + " (" + cur.source +
                       ") differs in size from the previous frame");
    }
    if (cur.size() != frame_size) allocate(cur.size());
    auto& ev = evidence;
    ev.frame = cur.index;
    ev.trusted = ego.ok;
    const Warp warp = ego.ok ? ego.warp : Warp::identity(ego.warp.model);
    pixel_imager.warp(prev.gray, warp, ev.warped_prev, &source_mask);
    ev.current = cur.gray;
    if (compensation.margin > 0) {
      cv::erode(source_mask, ev.valid, erode_kernel, {-1, -1}, 1, cv::BORDER_CONSTANT, cv::Scalar(0));
    } else {
      source_mask.copyTo(ev.valid);
    }

    // The model is defined on the previous frame; without it (first call, a gap, an
    // untrusted ego-motion, whose warp would smear it) it restarts there.
    if (!ego.ok || last_index != prev.index || apparent.empty()) start(prev.gray);
    const double inv = 1.0 / config.cell;
    const Warp grid_warp = rescale_warp(warp, {inv, inv}, grid_size);
    carry(apparent, grid_warp);
    carry(candidate, grid_warp);
    cell_stats(cur.gray);

    // Evidence against the carried apparent model, before this frame updates it: mean and
    // standard deviation bilinear between cell centres, the age test per cell.
    const auto min_age = static_cast<float>(config.min_age);
    for (int gy = 0; gy < grid_size.height; ++gy) {
      const auto* a = apparent.ptr<cv::Vec3f>(gy);
      float* mu = mean_grid.ptr<float>(gy);
      float* sd = std_grid.ptr<float>(gy);
      uchar* old = old_grid.ptr<uchar>(gy);
      for (int gx = 0; gx < grid_size.width; ++gx) {
        mu[gx] = a[gx][kMean], sd[gx] = std::sqrt(a[gx][kVar]), old[gx] = a[gx][kAge] >= min_age ? 255 : 0;
      }
    }
    const cv::Size padded(grid_size.width * config.cell, grid_size.height * config.cell);
    cv::resize(mean_grid, mean_px, padded, 0, 0, cv::INTER_LINEAR);
    cv::resize(std_grid, std_px, padded, 0, 0, cv::INTER_LINEAR);
    cv::resize(old_grid, old_px, padded, 0, 0, cv::INTER_NEAREST);
    const auto detect = static_cast<float>(config.detect_sigma), scale = static_cast<float>(config.scale);
    ev.diff.create(cur.size(), CV_32F);
    for (int y = 0; y < cur.gray.rows; ++y) {
      const uchar* g = cur.gray.ptr<uchar>(y);
      const uchar* v = ev.valid.ptr<uchar>(y);
      const uchar* old = old_px.ptr<uchar>(y);
      const float* mu = mean_px.ptr<float>(y);
      const float* sd = std_px.ptr<float>(y);
      float* d = ev.diff.ptr<float>(y);
      for (int x = 0; x < cur.gray.cols; ++x) {
        const float e = std::abs(static_cast<float>(g[x]) - mu[x]) / sd[x] - detect;
        const bool ok = v[x] != 0 && old[x] != 0;
        d[x] = ok && e > 0.0f ? e / (e + scale) : 0.0f;
      }
    }
    // R is where the model knows the background: newly seen cells are not in it.
    cv::bitwise_and(ev.valid, old_px(cv::Rect({0, 0}, cur.size())), ev.valid);
    cv::integral(ev.diff, ev.integral, CV_64F);

    update();
    last_index = cur.index;
    if (compensation.keep_raw_diff) {
      cv::absdiff(cur.gray, prev.gray, raw8);
      raw8.convertTo(ev.raw_diff, CV_32F, 1.0 / 255.0);
    }
    return ev;
  }
};

BackgroundEvidence::BackgroundEvidence(const BackgroundEvidenceConfig& config, const CompensationConfig& compensation)
    : impl_(std::make_unique<Impl>(config, compensation)) {}
BackgroundEvidence::~BackgroundEvidence() = default;
BackgroundEvidence::BackgroundEvidence(BackgroundEvidence&&) noexcept = default;
BackgroundEvidence& BackgroundEvidence::operator=(BackgroundEvidence&&) noexcept = default;

const MotionEvidence& BackgroundEvidence::compute(const Frame& prev, const Frame& cur, const EgoMotion& ego) {
  return impl_->compute(prev, cur, ego);
}
void BackgroundEvidence::reset() { impl_->reset(); }

const cv::Mat& BackgroundEvidence::background_mean() const {
  cv::extractChannel(impl_->apparent, impl_->view, kMean);
  return impl_->view;
}
const cv::Mat& BackgroundEvidence::background_age() const {
  cv::extractChannel(impl_->apparent, impl_->view, kAge);
  return impl_->view;
}

}  // namespace egotrack
