#include "egotrack/tracking/clustering.hpp"

#include <algorithm>
#include <climits>
#include <cmath>
#include <numbers>
#include <numeric>

#include <fmt/format.h>
#include <opencv2/imgproc.hpp>

#include "egotrack/core/error.hpp"

namespace egotrack {
namespace {

constexpr double kSqrt3 = 1.7320508075688772;
constexpr double kMinSupport = 0.02;  // relative support never goes below this
// Own-shift measurement: enough support pixels to tell shifts apart, few enough to stay cheap
// (every shift of the search is tried on every sample).
constexpr std::size_t kMinSamples = 16, kMaxSamples = 512;
// The growth window's least margin around a core (and, for join_traces, around a support), pixels.
constexpr int kMinReach = 32;

// Pixels whose centres lie in [lo, hi] (types.hpp convention: pixel i covers [i-0.5, i+0.5)).
cv::Rect pixels_of(const cv::Rect2d& box, cv::Size frame) {
  const int x0 = std::max(0, static_cast<int>(std::ceil(box.x)));
  const int y0 = std::max(0, static_cast<int>(std::ceil(box.y)));
  const int x1 = std::min(frame.width - 1, static_cast<int>(std::floor(box.x + box.width)));
  const int y1 = std::min(frame.height - 1, static_cast<int>(std::floor(box.y + box.height)));
  if (x1 < x0 || y1 < y0) return {};
  return {x0, y0, x1 - x0 + 1, y1 - y0 + 1};
}

// `r` enlarged by twice its size (at least kMinReach) on each side: where a support seeded in
// it may grow (not clipped to the frame).
cv::Rect growth_window(const cv::Rect& r) {
  const int mx = std::max(2 * r.width, kMinReach), my = std::max(2 * r.height, kMinReach);
  return {r.x - mx, r.y - my, r.width + 2 * mx, r.height + 2 * my};
}

cv::Rect2d box_of(const cv::Rect& pixels) {
  return {pixels.x - 0.5, pixels.y - 0.5, static_cast<double>(pixels.width), static_cast<double>(pixels.height)};
}

}  // namespace

ParticleClusterer::ParticleClusterer(const ClusterConfig& config, int step)
    : config_((validate(config), config)),
      search_(static_cast<int>(std::min<long long>(kMaxShiftSearch, static_cast<long long>(config.motion_search) *
                                                                         std::max(1, step)))),
      step_(std::max(1, step)) {}

std::vector<Cluster> ParticleClusterer::cluster(std::span<const Particle> particles, const MotionEvidence& evidence) {
  std::vector<Cluster> out;
  cluster(particles, evidence, out);
  return out;
}

bool ParticleClusterer::shifts_alike(const Accum& a, const Accum& b) {
  return std::max(std::abs(a.shift.x - b.shift.x), std::abs(a.shift.y - b.shift.y)) <= 1;
}

void ParticleClusterer::join(int a, int b) {
  const bool a_heavier = accum_[static_cast<std::size_t>(a)].w >= accum_[static_cast<std::size_t>(b)].w;
  accum_[static_cast<std::size_t>(a_heavier ? b : a)].root = a_heavier ? a : b;
}

int ParticleClusterer::find_root(int i) {
  while (accum_[static_cast<std::size_t>(i)].root != i) {
    auto& a = accum_[static_cast<std::size_t>(i)];
    a.root = accum_[static_cast<std::size_t>(a.root)].root;  // path halving
    i = a.root;
  }
  return i;
}

bool ParticleClusterer::sample_support(const cv::Rect& box, float thr, const cv::Mat& diff) {
  // Every k-th support pixel (row order), so that at most kMaxSamples are kept.
  long support = 0;
  for (int y = box.y; y < box.y + box.height; ++y) {
    const float* d = diff.ptr<float>(y);
    for (int x = box.x; x < box.x + box.width; ++x) support += d[x] > thr ? 1 : 0;
  }
  samples_.clear();
  if (support < static_cast<long>(kMinSamples)) return false;
  const long every = (support + kMaxSamples - 1) / static_cast<long>(kMaxSamples);
  long seen = 0;
  for (int y = box.y; y < box.y + box.height; ++y) {
    const float* d = diff.ptr<float>(y);
    for (int x = box.x; x < box.x + box.width; ++x) {
      if (d[x] > thr && seen++ % every == 0) samples_.emplace_back(x, y);
    }
  }
  return true;
}

bool ParticleClusterer::measure_shift(const cv::Rect& core, float thr, const MotionEvidence& ev, cv::Point2d guess,
                                      cv::Point& shift) {
  if (!sample_support(core, thr, ev.diff)) {
    // Particles on a body's interior, where the difference is dark: judge the core as a whole
    // (a grid of at most kMaxSamples pixels).
    const int step = std::max(1, static_cast<int>(std::ceil(std::sqrt(static_cast<double>(core.area()) / kMaxSamples))));
    for (int y = core.y; y < core.y + core.height; y += step) {
      for (int x = core.x; x < core.x + core.width; x += step) samples_.emplace_back(x, y);
    }
    if (samples_.size() < kMinSamples) return false;
  }
  auto cost = [&](int dx, int dy) {  // mean residual of the samples under shift (dx, dy)
    int used = 0;
    long sum = 0;
    for (const auto& p : samples_) {
      const int sx = p.x - dx, sy = p.y - dy;
      if (sx < 0 || sy < 0 || sx >= frame_.width || sy >= frame_.height || ev.valid.at<std::uint8_t>(sy, sx) == 0) {
        continue;
      }
      sum += std::abs(static_cast<int>(ev.current.at<std::uint8_t>(p.y, p.x)) -
                      static_cast<int>(ev.warped_prev.at<std::uint8_t>(sy, sx)));
      ++used;
    }
    // Shifts that leave most samples without a source are not judged.
    return 2 * used >= static_cast<int>(samples_.size()) ? static_cast<double>(sum) / used : HUGE_VAL;
  };
  const int r = search_;
  // The guess only centres the search; a non-finite or absurd one must not reach lround.
  auto centre = [](double v) { return std::isfinite(v) ? static_cast<int>(std::lround(std::clamp(v, -1e4, 1e4))) : 0; };
  double best = HUGE_VAL;
  auto search = [&](int gx, int gy) {
    for (int dy = gy - r; dy <= gy + r; ++dy) {
      for (int dx = gx - r; dx <= gx + r; ++dx) {
        const double c = cost(dx, dy);
        if (c < best) best = c, shift = {dx, dy};
      }
    }
  };
  search(centre(guess.x), centre(guess.y));
  if (step_ > 1 && camera_) {
    // Still in the image: current(p) = prev(p) = warped_prev(warp(p)), a shift of p - warp(p).
    const cv::Point2d p(core.x + 0.5 * core.width, core.y + 0.5 * core.height);
    const cv::Point2d still_in_image = p - camera_->map(p);
    const int sx = centre(still_in_image.x), sy = centre(still_in_image.y);
    // Only where the two searches do not overlap (else the first one covered it).
    if (std::abs(sx - centre(guess.x)) > r || std::abs(sy - centre(guess.y)) > r) search(sx, sy);
  }
  const double still = cost(0, 0);
  // No shift is the scene's own hypothesis; residue that no shift explains clearly better
  // (misregistration, parallax, noise) is not a moving body.
  if (shift == cv::Point(0, 0)) return false;
  return best < config_.motion_ratio * still;
}

double ParticleClusterer::ratio_under(const Accum& c, cv::Point shift, bool backward, const MotionEvidence& ev) {
  if (!sample_support(c.support, c.threshold, ev.diff)) return HUGE_VAL;
  long moved = 0, still = 0;
  int used = 0;
  for (const cv::Point& p : samples_) {
    // Forward: the pixel came from p - shift; backward: the body's pixel that was at p is now
    // at p + shift.
    const cv::Point q = backward ? p + shift : p - shift;
    if (q.x < 0 || q.y < 0 || q.x >= frame_.width || q.y >= frame_.height || ev.valid.at<std::uint8_t>(p) == 0 ||
        (!backward && ev.valid.at<std::uint8_t>(q) == 0)) {
      continue;
    }
    const int prev = ev.warped_prev.at<std::uint8_t>(p), cur = ev.current.at<std::uint8_t>(p);
    moved += backward ? std::abs(prev - static_cast<int>(ev.current.at<std::uint8_t>(q)))
                      : std::abs(cur - static_cast<int>(ev.warped_prev.at<std::uint8_t>(q)));
    still += std::abs(prev - cur);
    ++used;
  }
  // As measure_shift: most samples must be judged, and no residue means nothing to explain.
  if (2 * used < static_cast<int>(samples_.size()) || still == 0) return HUGE_VAL;
  return static_cast<double>(moved) / static_cast<double>(still);
}

bool ParticleClusterer::same_depth(float a, float b) const {
  if (!use_depth_ || !(a > 0.0f) || !(b > 0.0f)) return true;
  return std::abs(a - b) <= config_.depth_split * std::max(a, b) + config_.depth_noise;
}

void ParticleClusterer::measure_cell_disparities(const MotionEvidence& ev) {
  // Only pixels with evidence: an object's cell also holds the background around it, whose
  // disparity is another depth.
  constexpr std::size_t kMinMeasured = 4;
  // The pixels whose centres fall in cell k along an axis (binned as particles are, (x + 0.5) /
  // cell): x in [ceil(k cell - 0.5), ceil((k + 1) cell - 0.5)), clipped to the frame.
  auto first = [&](int k, int size) { return std::clamp(static_cast<int>(std::ceil(k * config_.cell - 0.5)), 0, size); };
  for (std::size_t c = 0; c < cell_label_.size(); ++c) {
    cell_disparity_[c] = 0.0f;
    if (cell_label_[c] != -2) continue;
    const int cx = static_cast<int>(c) % grid_cols_, cy = static_cast<int>(c) / grid_cols_;
    const int x0 = first(cx, frame_.width), x1 = first(cx + 1, frame_.width);
    const int y0 = first(cy, frame_.height), y1 = first(cy + 1, frame_.height);
    depth_samples_.clear();
    for (int y = y0; y < y1; ++y) {
      const float* d = ev.disparity.ptr<float>(y);
      const float* e = ev.diff.ptr<float>(y);
      for (int x = x0; x < x1; ++x) {
        if (e[x] > kMinSupport && d[x] > 0.0f && std::isfinite(d[x])) depth_samples_.push_back(d[x]);
      }
    }
    if (depth_samples_.size() < kMinMeasured) continue;
    auto mid = depth_samples_.begin() + static_cast<std::ptrdiff_t>(depth_samples_.size() / 2);
    std::nth_element(depth_samples_.begin(), mid, depth_samples_.end());
    cell_disparity_[c] = *mid;
  }
}

void ParticleClusterer::estimate_noise(const MotionEvidence& ev) {
  // Sensor noise from the frame's median |current - warped_prev| (the background's, mostly):
  // a residual r = |n1 - n2| of Gaussian noise has median 0.674 sigma_r, mean sqrt(2 / pi)
  // sigma_r and variance (1 - 2 / pi) sigma_r^2, so a 25-pixel sum of it has mean
  // 25 sqrt(2 / pi) sigma_r, and a difference of two such sums sd sqrt(50 (1 - 2 / pi)) sigma_r.
  noise_samples_.clear();
  for (int y = 0; y < frame_.height; y += 4) {
    const auto* c = ev.current.ptr<std::uint8_t>(y);
    const auto* p = ev.warped_prev.ptr<std::uint8_t>(y);
    const auto* v = ev.valid.ptr<std::uint8_t>(y);
    for (int x = y / 4 % 4; x < frame_.width; x += 4) {
      if (v[x] != 0) noise_samples_.push_back(static_cast<std::uint8_t>(std::abs(c[x] - p[x])));
    }
  }
  double median = 0.5;  // below one quantisation step: the noise of a clean synthetic pair
  if (!noise_samples_.empty()) {
    auto mid = noise_samples_.begin() + static_cast<std::ptrdiff_t>(noise_samples_.size() / 2);
    std::nth_element(noise_samples_.begin(), mid, noise_samples_.end());
    median = std::max(0.5, static_cast<double>(*mid));
  }
  const double sigma_r = median / 0.674;
  noise_floor_ = static_cast<float>(25.0 * std::sqrt(2.0 / std::numbers::pi) * sigma_r);
  noise_sd_ = static_cast<float>(config_.motion_significance * std::sqrt(25.0 * (1.0 - 2.0 / std::numbers::pi)) * sigma_r);
  noise_margin_ =
      static_cast<float>(config_.motion_significance * std::sqrt(50.0 * (1.0 - 2.0 / std::numbers::pi)) * sigma_r);
}

float ParticleClusterer::still_sum_at(int x, int y, const MotionEvidence& ev) const {
  // The 5x5 sum of |current - warped_prev| around (x, y), the border replicated as label_tile's.
  int sum = 0;
  for (int dy = -2; dy <= 2; ++dy) {
    const int yy = std::clamp(y + dy, 0, frame_.height - 1);
    const auto* c = ev.current.ptr<std::uint8_t>(yy);
    const auto* p = ev.warped_prev.ptr<std::uint8_t>(yy);
    for (int dx = -2; dx <= 2; ++dx) {
      const int xx = std::clamp(x + dx, 0, frame_.width - 1);
      sum += std::abs(c[xx] - p[xx]);
    }
  }
  return static_cast<float>(sum);
}

void ParticleClusterer::label_tile(int tile, const MotionEvidence& ev) {
  // Labels are made per tile on first use, so the cost follows the region grown, not the frame.
  const int tx = tile % tiles_x_, ty = tile / tiles_x_;
  const cv::Rect frame(0, 0, frame_.width, frame_.height);
  const cv::Rect t = cv::Rect(tx * kTile, ty * kTile, kTile, kTile) & frame;
  moving_(t).setTo(0);
  // Pixels x whose source x - shift lies in the frame, and the apron the 5x5 patches read.
  const cv::Rect domain = frame & (frame + shift_);
  const cv::Rect r = t & domain;
  if (r.area() == 0) return;
  constexpr int kHalf = 2;  // 5x5 patches
  const cv::Rect e = cv::Rect(r.x - kHalf, r.y - kHalf, r.width + 2 * kHalf, r.height + 2 * kHalf) & domain;
  cv::Mat still = residual_still_(e), moved = residual_shift_(e), s0 = sum_still_(e), s1 = sum_shift_(e);
  cv::absdiff(ev.current(e), ev.warped_prev(e), still);
  cv::absdiff(ev.current(e), ev.warped_prev(e - shift_), moved);
  // Sums of at most 25 * 255 (16 bits); isolated from the buffers' stale rest.
  cv::boxFilter(still, s0, CV_16U, {2 * kHalf + 1, 2 * kHalf + 1}, {-1, -1}, false,
                cv::BORDER_REPLICATE | cv::BORDER_ISOLATED);
  cv::boxFilter(moved, s1, CV_16U, {2 * kHalf + 1, 2 * kHalf + 1}, {-1, -1}, false,
                cv::BORDER_REPLICATE | cv::BORDER_ISOLATED);
  const auto ratio = static_cast<float>(config_.motion_ratio);
  const auto contrast = static_cast<float>(config_.motion_contrast * (2 * kHalf + 1) * (2 * kHalf + 1));
  if ((config_.motion_significance > 0.0 || check_source_) && noise_margin_ < 0) estimate_noise(ev);
  const float margin = config_.motion_significance > 0.0 ? noise_margin_ : HUGE_VALF;
  const float source_floor = std::max(contrast, noise_floor_ + noise_sd_);
  for (int y = r.y; y < r.y + r.height; ++y) {
    const auto* a = sum_still_.ptr<std::uint16_t>(y);
    const auto* b = sum_shift_.ptr<std::uint16_t>(y);
    const auto* v0 = ev.valid.ptr<std::uint8_t>(y);
    const auto* v1 = ev.valid.ptr<std::uint8_t>(y - shift_.y) - shift_.x;
    auto* m = moving_.ptr<std::uint8_t>(y);
    for (int x = r.x; x < r.x + r.width; ++x) {
      const float still_sum = a[x], shift_sum = b[x];
      // A body that moved farther than half its size left a ghost beside it: where it was and
      // no longer is, the shift compares background with unrelated background and no shift
      // compares it with the body, both wrong, and either may pass by chance (flat background:
      // the ratio; any background: the significance test, whose margin is the noise's). There
      // the shift's source x - shift shows the still background in both frames. A pixel of the
      // body comes from where the body was: off the body now (background there: it differs),
      // or, for under half of it, on the body's own texture at another offset.
      const bool explained = shift_sum < ratio * still_sum || still_sum - shift_sum > margin;
      m[x] = still_sum > contrast && explained && v0[x] != 0 && v1[x] != 0 &&
                     (!check_source_ || still_sum_at(x - shift_.x, y - shift_.y, ev) > source_floor)
                 ? 255 : 0;
    }
  }
}

bool ParticleClusterer::moving_at(int x, int y, const MotionEvidence& ev) {
  const int tile = (y / kTile) * tiles_x_ + x / kTile;
  if (tile_stamp_[static_cast<std::size_t>(tile)] != label_stamp_) {
    label_tile(tile, ev);
    tile_stamp_[static_cast<std::size_t>(tile)] = label_stamp_;
  }
  return moving_.at<std::uint8_t>(y, x) != 0;
}

void ParticleClusterer::grow(int index, const cv::Rect& core, const MotionEvidence& ev) {
  const cv::Rect frame(0, 0, frame_.width, frame_.height);
  // Search window: the core enlarged by twice its size (at least 32 px) on each side, so the
  // support can reach an object bigger than the particle cloud, but a large residue region
  // cannot pull the box across the frame.
  const cv::Rect window = growth_window(core) & frame;
  // Support threshold relative to the object's own contrast, capped by support_threshold: a
  // faint object (weak texture) keeps its extent, a strong one keeps residue out.
  const double core_mean = ev.integral.empty() ? config_.support_threshold
                                               : ev.window_mean(core.x, core.y, core.x + core.width, core.y + core.height);
  const double rel = config_.support_relative;
  const auto thr = static_cast<float>(
      rel > 0.0 ? std::min(config_.support_threshold, std::max(rel * core_mean, kMinSupport)) : config_.support_threshold);
  const int mine = stamp_ + index + 1;
  const int W = frame_.width;
  auto& self = accum_[static_cast<std::size_t>(index)];
  self.window = window;
  self.threshold = thr;
  pixels_.clear();

  const bool motion = config_.motion_region && !ev.current.empty() && ev.current.size() == frame_ &&
                      ev.current.type() == CV_8U && ev.warped_prev.size() == frame_ && ev.warped_prev.type() == CV_8U &&
                      ev.valid.size() == frame_ && ev.valid.type() == CV_8U;
  if (motion) {
    self.moving = measure_shift(core, thr, ev, {self.wvx / self.w, self.wvy / self.w}, self.shift);
    if (self.moving) {
      if (++label_stamp_ == INT_MAX) {
        std::fill(tile_stamp_.begin(), tile_stamp_.end(), 0);
        label_stamp_ = 1;
      }
      shift_ = self.shift;
      // Then its source is off the body for most of its pixels (see label_tile); below, the
      // place it left is a band the body still touches, not a body-sized ghost.
      check_source_ = 2 * std::abs(shift_.x) >= core.width || 2 * std::abs(shift_.y) >= core.height;
    }
  }
  // Difference support counts inside the search window only (residue next to an object must
  // not pull its box away); pixels that move with the cluster count anywhere, each of them
  // being evidence of the body itself.
  const bool moving = self.moving;
  auto support = [&](const float* d, int x, int y) {
    return (window.contains({x, y}) && d[x] > thr) || (moving && moving_at(x, y, ev));
  };

  auto meet = [&](int owner) {  // touching another cluster's support: the same object
    const int a = find_root(index), b = find_root(owner - stamp_ - 1);
    if (a == b) return;
    // Two clusters that each measured their own shift are one body only if it is the same.
    const auto& other = accum_[static_cast<std::size_t>(owner - stamp_ - 1)];
    if (self.moving && other.moving && !shifts_alike(self, other)) return;
    join(a, b);
  };
  // Neighbours within kReach pixels: the difference image of a moving object is broken
  // (uniform parts do not difference), so the flood bridges gaps of kReach - 1 pixels.
  constexpr int kReach = 2;

  // With depth (depth_split): seeded only at the cluster's own depth, grown across no depth step.
  const bool depth = use_depth_;
  auto disparity_at = [&](int x, int y) { return ev.disparity.at<float>(y, x); };
  for (int y = core.y; y < core.y + core.height; ++y) {
    const float* d = ev.diff.ptr<float>(y);
    for (int x = core.x; x < core.x + core.width; ++x) {
      if (!support(d, x, y) || (depth && !same_depth(disparity_at(x, y), self.disparity))) continue;
      const int p = y * W + x;
      const int o = owner_[static_cast<std::size_t>(p)];
      if (o == mine) continue;
      if (o > stamp_) {
        meet(o);
        continue;
      }
      owner_[static_cast<std::size_t>(p)] = mine;
      stack_.push_back(p);
      while (!stack_.empty()) {
        const int q = stack_.back();
        stack_.pop_back();
        const int qx = q % W, qy = q / W;
        pixels_.emplace_back(qx, qy);
        const float q_disparity = depth ? disparity_at(qx, qy) : 0.0f;
        const cv::Rect& reach = moving ? frame : window;
        const int ya = std::max(qy - kReach, reach.y), yb = std::min(qy + kReach, reach.y + reach.height - 1);
        const int xa = std::max(qx - kReach, reach.x), xb = std::min(qx + kReach, reach.x + reach.width - 1);
        for (int ny = ya; ny <= yb; ++ny) {
          const float* row = ev.diff.ptr<float>(ny);
          for (int nx = xa; nx <= xb; ++nx) {
            if (!support(row, nx, ny) || (depth && !same_depth(q_disparity, disparity_at(nx, ny)))) continue;
            const int r = ny * W + nx;
            const int ro = owner_[static_cast<std::size_t>(r)];
            if (ro == mine) continue;
            if (ro > stamp_) {
              meet(ro);
              continue;
            }
            owner_[static_cast<std::size_t>(r)] = mine;
            stack_.push_back(r);
          }
        }
      }
    }
  }
  if (pixels_.empty()) return;
  self.support = extend_into_unseen_border(trimmed_box(pixels_), ev.valid);
}

cv::Rect ParticleClusterer::extend_into_unseen_border(cv::Rect box, const cv::Mat& valid) const {
  // Beside the frame border the previous frame did not see (the camera moved, plus the
  // margin), I_d is 0 whatever is there: an object whose support reaches that band continues
  // into it as far as we know, so its box goes on to the frame edge. Without this, every
  // object entering or leaving loses the band's 5-10 px and, small as it then is, its IoU.
  if (valid.empty() || valid.size() != frame_ || box.area() == 0) return box;
  const int cx = box.x + box.width / 2, cy = box.y + box.height / 2;
  auto unseen_to_edge = [&](int x, int y, int dx, int dy) {  // is every pixel from (x, y) on invalid?
    for (; x >= 0 && y >= 0 && x < frame_.width && y < frame_.height; x += dx, y += dy) {
      if (valid.at<std::uint8_t>(y, x) != 0) return false;
    }
    return true;
  };
  constexpr int kGap = 2;  // the support may stop this many pixels short of the band
  auto reaches = [&](int x, int y, int dx, int dy) {
    for (int k = 1; k <= kGap + 1; ++k) {
      const int px = x + k * dx, py = y + k * dy;
      if (px < 0 || py < 0 || px >= frame_.width || py >= frame_.height) return k > 1;  // at the edge already
      if (valid.at<std::uint8_t>(py, px) == 0) return unseen_to_edge(px, py, dx, dy);
    }
    return false;
  };
  const int x1 = box.x + box.width - 1, y1 = box.y + box.height - 1;
  int left = box.x, top = box.y, right = x1, bottom = y1;
  if (box.x > 0 && reaches(box.x, cy, -1, 0)) left = 0;
  if (box.y > 0 && reaches(cx, box.y, 0, -1)) top = 0;
  if (x1 < frame_.width - 1 && reaches(x1, cy, 1, 0)) right = frame_.width - 1;
  if (y1 < frame_.height - 1 && reaches(cx, y1, 0, 1)) bottom = frame_.height - 1;
  return {left, top, right - left + 1, bottom - top + 1};
}

cv::Rect ParticleClusterer::trimmed_box(const std::vector<cv::Point>& pixels) {
  // Projection trim: drop border rows, then columns, holding less than kTrim of the fullest
  // one's support. Thin residue lines attached to an object (a depth edge, the frame border)
  // would otherwise stretch its box along them.
  constexpr double kTrim = 0.15;
  int x0 = INT_MAX, y0 = INT_MAX, x1 = INT_MIN, y1 = INT_MIN;
  for (const auto& p : pixels) x0 = std::min(x0, p.x), x1 = std::max(x1, p.x), y0 = std::min(y0, p.y), y1 = std::max(y1, p.y);
  auto trim = [&](std::vector<int>& count, int& lo, int& hi) {
    const int peak = *std::max_element(count.begin(), count.end());
    const auto need = static_cast<int>(std::ceil(kTrim * peak));
    int a = 0, b = static_cast<int>(count.size()) - 1;
    while (a < b && count[static_cast<std::size_t>(a)] < need) ++a;
    while (b > a && count[static_cast<std::size_t>(b)] < need) --b;
    hi = lo + b;
    lo = lo + a;
  };
  projection_.assign(static_cast<std::size_t>(y1 - y0 + 1), 0);
  for (const auto& p : pixels) ++projection_[static_cast<std::size_t>(p.y - y0)];
  trim(projection_, y0, y1);
  projection_.assign(static_cast<std::size_t>(x1 - x0 + 1), 0);
  for (const auto& p : pixels) {
    if (p.y >= y0 && p.y <= y1) ++projection_[static_cast<std::size_t>(p.x - x0)];
  }
  trim(projection_, x0, x1);
  return {x0, y0, x1 - x0 + 1, y1 - y0 + 1};
}

void ParticleClusterer::cluster(std::span<const Particle> particles, const MotionEvidence& ev,
                                std::vector<Cluster>& out) {
  out.clear();
  if (ev.diff.empty() || ev.diff.type() != CV_32F) {
    throw InputError(fmt::format("motion evidence of frame {}: diff must be a non-empty CV_32F image", ev.frame));
  }
  const double cell = config_.cell;
  if (ev.size() != frame_) {  // first frame, or a new size: (re)allocate once
    frame_ = ev.size();
    grid_cols_ = static_cast<int>(std::ceil(frame_.width / cell));
    grid_rows_ = static_cast<int>(std::ceil(frame_.height / cell));
    cell_weight_.assign(static_cast<std::size_t>(grid_cols_) * grid_rows_, 0.0);
    cell_count_.assign(cell_weight_.size(), 0);
    cell_label_.assign(cell_weight_.size(), -1);
    cell_disparity_.assign(cell_weight_.size(), 0.0f);
    owner_.assign(static_cast<std::size_t>(frame_.area()), 0);
    stamp_ = 0;
    if (config_.motion_region) {
      // Written now, so that later frames touch no fresh page wherever their bodies are.
      for (cv::Mat* m : {&residual_still_, &residual_shift_, &moving_}) *m = cv::Mat::zeros(frame_, CV_8U);
      for (cv::Mat* m : {&sum_still_, &sum_shift_}) *m = cv::Mat::zeros(frame_, CV_16U);
      tiles_x_ = (frame_.width + kTile - 1) / kTile;
      tile_stamp_.assign(static_cast<std::size_t>(tiles_x_) * ((frame_.height + kTile - 1) / kTile), 0);
      label_stamp_ = 0;
      samples_.reserve(kMaxSamples);
    }
  }
  noise_margin_ = -1;
  use_depth_ = config_.depth_split > 0.0 && !ev.disparity.empty() && ev.disparity.size() == frame_ &&
               ev.disparity.type() == CV_32F;
  if (particles.empty()) return;
  std::fill(cell_weight_.begin(), cell_weight_.end(), 0.0);
  std::fill(cell_count_.begin(), cell_count_.end(), 0);

  // 1. Occupancy grid.
  particle_cell_.resize(particles.size());
  double total = 0.0;
  const double inv = 1.0 / cell;
  for (std::size_t i = 0; i < particles.size(); ++i) {
    const Particle& p = particles[i];
    const double w = std::isfinite(p.weight) && p.weight > 0 ? p.weight : 0.0;
    total += w;
    particle_cell_[i] = -1;
    // Shift by half a pixel: pixel centres are integers, the frame spans [-0.5, size - 0.5).
    const double gx = (p.x + 0.5) * inv, gy = (p.y + 0.5) * inv;
    if (!(gx >= 0.0 && gy >= 0.0 && p.x < frame_.width - 0.5f && p.y < frame_.height - 0.5f)) continue;
    const int c = std::min(static_cast<int>(gy), grid_rows_ - 1) * grid_cols_ + std::min(static_cast<int>(gx), grid_cols_ - 1);
    particle_cell_[i] = c;
    cell_weight_[static_cast<std::size_t>(c)] += w;
    ++cell_count_[static_cast<std::size_t>(c)];
  }
  if (!(total > 0.0)) return;
  const double occupied = config_.min_cell_weight * total / static_cast<double>(particles.size());

  // 2. 8-connected components of occupied cells.
  for (std::size_t c = 0; c < cell_label_.size(); ++c) {
    cell_label_[c] = cell_count_[c] > 0 && cell_weight_[c] >= occupied && cell_weight_[c] > 0.0 ? -2 : -1;
  }
  if (use_depth_) measure_cell_disparities(ev);
  int labels = 0;
  for (int c0 = 0; c0 < static_cast<int>(cell_label_.size()); ++c0) {
    if (cell_label_[static_cast<std::size_t>(c0)] != -2) continue;
    cell_label_[static_cast<std::size_t>(c0)] = labels;
    stack_.push_back(c0);
    while (!stack_.empty()) {
      const int c = stack_.back();
      stack_.pop_back();
      const int cx = c % grid_cols_, cy = c / grid_cols_;
      for (int dy = -1; dy <= 1; ++dy) {
        for (int dx = -1; dx <= 1; ++dx) {
          const int nx = cx + dx, ny = cy + dy;
          if (nx < 0 || ny < 0 || nx >= grid_cols_ || ny >= grid_rows_) continue;
          const auto n = static_cast<std::size_t>(ny * grid_cols_ + nx);
          if (cell_label_[n] != -2) continue;
          // A depth step between neighbours is where one object ends and another begins.
          if (use_depth_ && !same_depth(cell_disparity_[static_cast<std::size_t>(c)], cell_disparity_[n])) continue;
          cell_label_[n] = labels;
          stack_.push_back(static_cast<int>(n));
        }
      }
    }
    ++labels;
  }

  // 3. Statistics per component (relative to the frame centre, to keep the sums small).
  accum_.assign(static_cast<std::size_t>(labels), Accum{});
  const double ox = frame_.width * 0.5, oy = frame_.height * 0.5;
  for (std::size_t i = 0; i < particles.size(); ++i) {
    const int c = particle_cell_[i];
    if (c < 0) continue;
    const int l = cell_label_[static_cast<std::size_t>(c)];
    if (l < 0) continue;
    const Particle& p = particles[i];
    const double w = std::isfinite(p.weight) && p.weight > 0 ? p.weight : 0.0;
    const double x = p.x - ox, y = p.y - oy;
    auto& a = accum_[static_cast<std::size_t>(l)];
    a.w += w, a.wx += w * x, a.wy += w * y, a.wxx += w * x * x, a.wxy += w * x * y, a.wyy += w * y * y;
    a.wvx += w * p.vx, a.wvy += w * p.vy;
    ++a.n;
  }
  if (use_depth_) {
    // Each cluster's depth: the weighted median of its measured cells' disparities.
    cell_depths_.clear();
    for (std::size_t c = 0; c < cell_label_.size(); ++c) {
      if (cell_label_[c] >= 0 && cell_disparity_[c] > 0.0f) cell_depths_.push_back({cell_label_[c], cell_disparity_[c], cell_weight_[c]});
    }
    std::sort(cell_depths_.begin(), cell_depths_.end(), [](const CellDepth& a, const CellDepth& b) {
      return a.label != b.label ? a.label < b.label : a.disparity < b.disparity;
    });
    for (std::size_t i = 0; i < cell_depths_.size();) {
      std::size_t j = i;
      double sum = 0.0;
      while (j < cell_depths_.size() && cell_depths_[j].label == cell_depths_[i].label) sum += cell_depths_[j++].weight;
      double below = 0.0;
      for (std::size_t k = i; k < j; ++k) {
        below += cell_depths_[k].weight;
        if (2.0 * below >= sum) {
          accum_[static_cast<std::size_t>(cell_depths_[i].label)].disparity = cell_depths_[k].disparity;
          break;
        }
      }
      i = j;
    }
  }
  auto core_box = [&](const Accum& a) {
    const double mx = a.wx / a.w, my = a.wy / a.w;
    const double sx = std::sqrt(std::max(0.0, a.wxx / a.w - mx * mx));
    const double sy = std::sqrt(std::max(0.0, a.wyy / a.w - my * my));
    // Uniform spread over width L has sigma L / sqrt(12): mean +- sqrt(3) sigma is its extent.
    const double hx = std::max(kSqrt3 * sx, 0.5 * cell), hy = std::max(kSqrt3 * sy, 0.5 * cell);
    return cv::Rect2d(mx + ox - hx, my + oy - hy, 2 * hx, 2 * hy);
  };

  // 4. Keep the heavy ones; grow their boxes over the support, heaviest first (merges
  //    then fold lighter clusters into heavier ones).
  std::vector<int>& survivors = survivors_;
  survivors.clear();
  for (int l = 0; l < labels; ++l) {
    auto& a = accum_[static_cast<std::size_t>(l)];
    a.root = l;
    if (a.w >= config_.min_mass * total && a.w > 0.0 && a.n >= config_.min_particles) survivors.push_back(l);
    else a.root = -1;
  }
  std::sort(survivors.begin(), survivors.end(), [&](int a, int b) {
    return accum_[static_cast<std::size_t>(a)].w > accum_[static_cast<std::size_t>(b)].w;
  });
  const bool can_grow = config_.grow_box && ev.diff.size() == frame_;
  if (can_grow) {
    if (stamp_ > INT_MAX / 2 - labels - 1) {
      std::fill(owner_.begin(), owner_.end(), 0);
      stamp_ = 0;
    }
    for (const int l : survivors) grow(l, pixels_of(core_box(accum_[static_cast<std::size_t>(l)]), frame_), ev);
    stamp_ += labels + 1;
  }

  // 4b. Clusters that shift alike and whose grown boxes overlap are one body (see the key).
  if (can_grow && config_.motion_region && config_.merge_overlapping) {
    for (std::size_t i = 0; i < survivors.size(); ++i) {
      const auto& a = accum_[static_cast<std::size_t>(survivors[i])];
      if (!a.moving || a.support.area() == 0) continue;
      for (std::size_t j = i + 1; j < survivors.size(); ++j) {
        const auto& b = accum_[static_cast<std::size_t>(survivors[j])];
        if (!b.moving || b.support.area() == 0 || (a.support & b.support).area() == 0 || !shifts_alike(a, b)) continue;
        const int ra = find_root(survivors[i]), rb = find_root(survivors[j]);
        if (ra != rb) join(ra, rb);
      }
    }
  }

  // 4c. A cluster where the previous frame shows a moving body is the band that body uncovered
  //     (see the key): it joins the body that explains it best, carried by that body's shift.
  if (can_grow && config_.motion_region && config_.join_traces) {
    const cv::Rect frame(0, 0, frame_.width, frame_.height);
    for (const int t : survivors) {
      auto& trace = accum_[static_cast<std::size_t>(t)];
      if (trace.support.area() == 0) continue;
      int best = -1;
      double best_ratio = config_.motion_ratio;
      // One that measured a shift of its own (a band and a straight edge fit some wrong shift,
      // the aperture problem) is a band only where the body's explains it better than its own.
      if (trace.moving) best_ratio = std::min(best_ratio, ratio_under(trace, trace.shift, false, ev));
      for (const int b : survivors) {
        const auto& body = accum_[static_cast<std::size_t>(b)];
        if (!body.moving || body.support.area() == 0 || find_root(b) == find_root(t) ||
            (trace.moving && (body.w <= trace.w || shifts_alike(trace, body)))) {
          continue;
        }
        // Within reach: its growth window, or such a window around its support (the band lies
        // behind the body, beyond a dark interior that neither particles nor support cover).
        const cv::Rect near = body.window | growth_window(body.support);
        if (((trace.support + body.shift) & near).area() == 0) continue;
        const double r = ratio_under(trace, body.shift, true, ev);
        if (r < best_ratio) best_ratio = r, best = b;
      }
      if (best < 0) continue;
      trace.support = (trace.support + accum_[static_cast<std::size_t>(best)].shift) & frame;
      if (trace.support.area() == 0) continue;
      join(find_root(t), find_root(best));
    }
  }

  // 5. Fold merged clusters into their roots; emit.
  for (const int l : survivors) {
    const int r = find_root(l);
    if (r == l) continue;
    auto& a = accum_[static_cast<std::size_t>(r)];
    const auto& b = accum_[static_cast<std::size_t>(l)];
    a.w += b.w, a.wx += b.wx, a.wy += b.wy, a.wxx += b.wxx, a.wxy += b.wxy, a.wyy += b.wyy;
    a.wvx += b.wvx, a.wvy += b.wvy, a.n += b.n;
    a.support = a.support.area() == 0 ? b.support : b.support.area() == 0 ? a.support : (a.support | b.support);
    if (!a.moving && b.moving) a.moving = true, a.shift = b.shift;  // merged bodies shift alike (1 px)
  }
  const double max_area = config_.max_box_area * frame_.area();
  for (const int l : survivors) {
    if (find_root(l) != l) continue;
    const auto& a = accum_[static_cast<std::size_t>(l)];
    Cluster c;
    c.num_particles = a.n;
    c.mass = a.w;
    const double mx = a.wx / a.w, my = a.wy / a.w;
    c.mean = {mx + ox, my + oy};
    c.covariance = cv::Matx22d(a.wxx / a.w - mx * mx, a.wxy / a.w - mx * my, a.wxy / a.w - mx * my, a.wyy / a.w - my * my);
    c.velocity = {a.wvx / a.w, a.wvy / a.w};
    c.shift_measured = a.moving;
    if (a.moving) c.shift = cv::Point2d(a.shift);
    c.box = a.support.area() > 0 ? box_of(a.support) : core_box(a);
    if (c.box.area() > max_area) continue;
    const cv::Rect px = pixels_of(c.box, frame_);
    c.evidence = ev.integral.empty() ? 0.0 : ev.window_mean(px.x, px.y, px.x + px.width, px.y + px.height);
    out.push_back(c);
  }
  std::sort(out.begin(), out.end(), [](const Cluster& a, const Cluster& b) { return a.mass > b.mass; });
}

std::vector<Cluster> cluster_particles(std::span<const Particle> particles, const MotionEvidence& evidence,
                                       const ClusterConfig& config) {
  ParticleClusterer clusterer(config);
  return clusterer.cluster(particles, evidence);
}

}  // namespace egotrack
