#include "egotrack/tracking/particle_filter.hpp"

#include <limits>
#include <numbers>
#include <stdexcept>

#include <tbb/blocked_range.h>

namespace egotrack {

Rng Rng::stream(std::uint64_t seed, std::uint64_t generation, std::uint64_t index) {
  // Counter-based seeding: three rounds of the bijective mix, so neighbouring
  // (generation, index) pairs give unrelated streams.
  std::uint64_t s = mix(seed + 0x9e3779b97f4a7c15ULL);
  s = mix(s ^ (generation * 0xd1b54a32d192ed03ULL + 0x8cb92ba72f3d8dd7ULL));
  s = mix(s ^ (index * 0xaef17502108ef2d9ULL + 0x632be59bd9b4e019ULL));
  return Rng(s);
}

double normal_quantile(double p) {
  if (!(p > 0.0 && p < 1.0)) throw std::invalid_argument("normal_quantile: p must lie in (0, 1)");
  // Solve Phi(z) = p with Newton steps on Phi(z) = erfc(-z / sqrt 2) / 2, kept inside a
  // shrinking bracket (bisection whenever Newton would leave it). Phi is monotone, so this
  // converges for every p; double precision gives |Phi(z) - p| at the rounding level.
  double lo = -40.0, hi = 40.0, z = 0.0;
  for (int i = 0; i < 200; ++i) {
    const double f = 0.5 * std::erfc(-z / std::numbers::sqrt2) - p;
    if (f == 0.0) return z;
    if (f < 0.0) lo = z; else hi = z;
    const double density = std::exp(-0.5 * z * z) / std::sqrt(2.0 * std::numbers::pi);
    double next = density > 0.0 ? z - f / density : 0.5 * (lo + hi);
    if (!(next > lo && next < hi)) next = 0.5 * (lo + hi);
    if (std::abs(next - z) <= 1e-15 * std::max(1.0, std::abs(z))) return next;
    z = next;
  }
  return z;
}

double kld_bound(int k, double epsilon, double delta) {
  if (!(epsilon > 0.0)) throw std::invalid_argument("kld_bound: epsilon must be positive");
  if (k <= 1) return 0.0;
  const double z = normal_quantile(1.0 - delta);
  const double dof = k - 1;
  const double a = 2.0 / (9.0 * dof);
  const double c = 1.0 - a + std::sqrt(a) * z;
  return dof / (2.0 * epsilon) * c * c * c;
}

EvidenceSampler::EvidenceSampler(int min_cell, double power) : min_cell_(min_cell), cell_(min_cell), power_(power) {
  if (min_cell < 1) throw std::invalid_argument("EvidenceSampler: cell must be at least 1");
  if (!(power > 0.0)) throw std::invalid_argument("EvidenceSampler: power must be positive");
}

bool EvidenceSampler::build(const MotionEvidence& evidence) {
  size_ = evidence.size();
  total_ = 0.0;
  if (evidence.integral.empty() || size_.area() == 0) return false;
  // Cells grow with the frame (4 px at 240 rows, 8 at 480): the proposal keeps its detail
  // relative to the objects, and the pass over the integral image stays small (measured:
  // the 4 px grid of a 640x480 frame cost ~100 us, two thirds of a 1000-particle step).
  cell_ = std::max(min_cell_, size_.height / 60);
  grid_cols_ = (size_.width + cell_ - 1) / cell_;
  grid_rows_ = (size_.height + cell_ - 1) / cell_;
  cdf_.resize(static_cast<std::size_t>(grid_cols_) * grid_rows_);  // no-op after the first frame
  const bool square = power_ == 2.0, linear = power_ == 1.0;
  const int full_cols = size_.width / cell_;  // cells not cut by the right border
  const double area_full = static_cast<double>(cell_) * cell_;
  // Serial on purpose: the grid has ~4800 cells at any frame size (15 us); the parallel
  // version measured 31-66 us on two threads, most of it waking the worker between the
  // resampling and the filter's parallel pass.
  double cum = 0.0;
  for (int gy = 0; gy < grid_rows_; ++gy) {
    const int y0 = gy * cell_, y1 = std::min(size_.height, y0 + cell_);
    const double* top = evidence.integral.ptr<double>(y0);
    const double* bottom = evidence.integral.ptr<double>(y1);
    const int h = y1 - y0;
    double* row = cdf_.data() + static_cast<std::size_t>(gy) * grid_cols_;
    // Pass 1, branch-free: each cell's mean (the band's cumulative difference at its edges).
    const double inv = 1.0 / (cell_ * h);
    for (int gx = 0; gx < full_cols; ++gx) {
      const int x0 = gx * cell_, x1 = x0 + cell_;
      row[gx] = ((bottom[x1] - top[x1]) - (bottom[x0] - top[x0])) * inv;
    }
    if (full_cols < grid_cols_) {
      const int x0 = full_cols * cell_, x1 = size_.width;
      row[full_cols] = ((bottom[x1] - top[x1]) - (bottom[x0] - top[x0])) / ((x1 - x0) * h);
    }
    // Pass 2: shape like the likelihood, weigh by the cell's share of a full cell (only
    // border cells differ), and accumulate in row-major order.
    for (int gx = 0; gx < grid_cols_; ++gx) {
      const double mean = std::max(0.0, row[gx]);
      double m = linear ? mean : square ? mean * mean : std::pow(mean, power_);
      if (h != cell_ || gx >= full_cols) m *= (std::min(size_.width, (gx + 1) * cell_) - gx * cell_) * h / area_full;
      row[gx] = (cum += m);
    }
  }
  xmax_ = std::nextafter(static_cast<float>(size_.width) - 0.5f, 0.0f);
  ymax_ = std::nextafter(static_cast<float>(size_.height) - 0.5f, 0.0f);
  total_ = cum;
  return total_ > 0.0;
}

cv::Point2f EvidenceSampler::sample(Rng& rng) const {
  const double u = rng.uniform_double() * total_;
  auto it = std::upper_bound(cdf_.begin(), cdf_.end(), u);
  if (it == cdf_.end()) --it;
  const auto idx = static_cast<int>(it - cdf_.begin());
  const int gx = idx % grid_cols_, gy = idx / grid_cols_;
  const float x = static_cast<float>(gx * cell_) + rng.uniform() * static_cast<float>(cell_);
  const float y = static_cast<float>(gy * cell_) + rng.uniform() * static_cast<float>(cell_);
  // Keep inside the frame (the last cells may be cut by the border).
  return {std::min(x - 0.5f, xmax_), std::min(y - 0.5f, ymax_)};
}

void EvidenceSampler::comb(std::size_t count, Rng& rng) {
  // The teeth in the serial order and precision (a running sum), so that any split of the
  // walk finds the cells a serial walk would.
  const double step = total_ / static_cast<double>(count);
  teeth_.resize(count);
  double tooth = rng.uniform_double() * step;
  for (auto& t : teeth_) {
    t = tooth;
    tooth += step;
  }
}

void EvidenceSampler::draw(std::size_t count, Rng& rng, std::vector<cv::Point2f>& out) {
  if (count == 0) return;
  comb(count, rng);
  const std::size_t base = out.size();
  out.resize(base + count);
  cv::Point2f* dst = out.data() + base;
  const Rng start = rng;
  parallel::for_range(tbb::blocked_range<std::size_t>(0, count, 1024), [&](const tbb::blocked_range<std::size_t>& r) {
    Rng local = start;
    local.discard(2 * r.begin());
    walk_comb(r.begin(), r.end(), local, [&](std::size_t j, cv::Point2f p) { dst[j] = p; });
  });
  rng.discard(2 * count);
}

}  // namespace egotrack
