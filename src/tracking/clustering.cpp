#include "egotrack/tracking/clustering.hpp"

#include <algorithm>
#include <climits>
#include <cmath>
#include <numeric>

#include <fmt/format.h>

#include "egotrack/core/error.hpp"

namespace egotrack {
namespace {

constexpr double kSqrt3 = 1.7320508075688772;
constexpr double kMinSupport = 0.02;  // relative support never goes below this

// Pixels whose centres lie in [lo, hi] (types.hpp convention: pixel i covers [i-0.5, i+0.5)).
cv::Rect pixels_of(const cv::Rect2d& box, cv::Size frame) {
  const int x0 = std::max(0, static_cast<int>(std::ceil(box.x)));
  const int y0 = std::max(0, static_cast<int>(std::ceil(box.y)));
  const int x1 = std::min(frame.width - 1, static_cast<int>(std::floor(box.x + box.width)));
  const int y1 = std::min(frame.height - 1, static_cast<int>(std::floor(box.y + box.height)));
  if (x1 < x0 || y1 < y0) return {};
  return {x0, y0, x1 - x0 + 1, y1 - y0 + 1};
}

cv::Rect2d box_of(const cv::Rect& pixels) {
  return {pixels.x - 0.5, pixels.y - 0.5, static_cast<double>(pixels.width), static_cast<double>(pixels.height)};
}

}  // namespace

ParticleClusterer::ParticleClusterer(const ClusterConfig& config) : config_((validate(config), config)) {}

std::vector<Cluster> ParticleClusterer::cluster(std::span<const Particle> particles, const MotionEvidence& evidence) {
  std::vector<Cluster> out;
  cluster(particles, evidence, out);
  return out;
}

int ParticleClusterer::find_root(int i) {
  while (accum_[static_cast<std::size_t>(i)].root != i) {
    auto& a = accum_[static_cast<std::size_t>(i)];
    a.root = accum_[static_cast<std::size_t>(a.root)].root;  // path halving
    i = a.root;
  }
  return i;
}

void ParticleClusterer::grow(int index, const cv::Rect& core, const MotionEvidence& ev) {
  const cv::Rect frame(0, 0, frame_.width, frame_.height);
  // Search window: the core enlarged by twice its size (at least 32 px) on each side, so the
  // support can reach an object bigger than the particle cloud, but a large residue region
  // cannot pull the box across the frame.
  const int mx = std::max(2 * core.width, 32), my = std::max(2 * core.height, 32);
  const cv::Rect window = cv::Rect(core.x - mx, core.y - my, core.width + 2 * mx, core.height + 2 * my) & frame;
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
  pixels_.clear();

  auto meet = [&](int owner) {  // touching another cluster's support: the same object
    const int a = find_root(index), b = find_root(owner - stamp_ - 1);
    if (a == b) return;
    const bool a_heavier = accum_[static_cast<std::size_t>(a)].w >= accum_[static_cast<std::size_t>(b)].w;
    accum_[static_cast<std::size_t>(a_heavier ? b : a)].root = a_heavier ? a : b;
  };
  // Neighbours within kReach pixels: the difference image of a moving object is broken
  // (uniform parts do not difference), so the flood bridges gaps of kReach - 1 pixels.
  constexpr int kReach = 2;

  for (int y = core.y; y < core.y + core.height; ++y) {
    const float* d = ev.diff.ptr<float>(y);
    for (int x = core.x; x < core.x + core.width; ++x) {
      if (!(d[x] > thr)) continue;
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
        const int ya = std::max(qy - kReach, window.y), yb = std::min(qy + kReach, window.y + window.height - 1);
        const int xa = std::max(qx - kReach, window.x), xb = std::min(qx + kReach, window.x + window.width - 1);
        for (int ny = ya; ny <= yb; ++ny) {
          const float* row = ev.diff.ptr<float>(ny);
          for (int nx = xa; nx <= xb; ++nx) {
            if (!(row[nx] > thr)) continue;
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
    owner_.assign(static_cast<std::size_t>(frame_.area()), 0);
    stamp_ = 0;
  }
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

  // 5. Fold merged clusters into their roots; emit.
  for (const int l : survivors) {
    const int r = find_root(l);
    if (r == l) continue;
    auto& a = accum_[static_cast<std::size_t>(r)];
    const auto& b = accum_[static_cast<std::size_t>(l)];
    a.w += b.w, a.wx += b.wx, a.wy += b.wy, a.wxx += b.wxx, a.wxy += b.wxy, a.wyy += b.wyy;
    a.wvx += b.wvx, a.wvy += b.wvy, a.n += b.n;
    a.support = a.support.area() == 0 ? b.support : b.support.area() == 0 ? a.support : (a.support | b.support);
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
