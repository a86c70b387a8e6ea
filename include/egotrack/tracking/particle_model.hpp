#pragma once
/// @file particle_model.hpp
/// The default particle model: position and own velocity in pixels (Jung & Sukhatme's, ego-motion
/// report Eq. 8-9), and the filter type built on it.

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <span>
#include <vector>

#include "egotrack/tracking/config.hpp"
#include "egotrack/tracking/particle_filter.hpp"
#include "egotrack/core/types.hpp"

namespace egotrack {

/// State of one particle of the default model.
struct PositionVelocity {
  float x = 0, y = 0;    ///< Position in the current frame, pixels.
  float vx = 0, vy = 0;  ///< Own velocity (ego-motion removed), pixels per frame.
};

/// Where fresh particles should start with a known velocity: the predicted box of an object
/// whose own displacement was measured (a cluster's shift), in the current frame's pixels.
struct SpawnHint {
  cv::Rect2f box;        ///< Predicted extent of the object in the current frame.
  cv::Point2f velocity;  ///< Its own displacement per processed frame, pixels.
};

/// Position-velocity model.
/// - predict: the particle first rides the frame's ego-motion (ego.warp.map; identity when
///   ego.ok is false; the velocity is turned by the warp's linear part), then
///   x += vx + N(0, position_noise), v = velocity_damping * v + N(0, velocity_noise) (Eq. 8);
/// - likelihood: (mean of I_d over the m x m window around the particle + likelihood_floor)
///   ^ likelihood_power (Eq. 9, from the integral image in O(1)); a particle outside the frame
///   gets the floor alone;
/// - bin: (x / bin_size, y / bin_size, vx / bin_velocity, vy / bin_velocity) cells;
/// - spawned particles get their velocity from the stationary law of the velocity random walk
///   (std velocity_noise / sqrt(1 - damping^2), capped at 4 velocity_noise); inside the box of
///   a spawn hint (set_spawn_hints), the hint's velocity + N(0, velocity_noise) instead.
class PositionVelocityModel {
 public:
  using State = PositionVelocity;

  /// Takes the motion and measurement tunables of `config` (validated by the filter).
  explicit PositionVelocityModel(const ParticleFilterConfig& config);

  void predict(State& s, const EgoMotion& ego, Rng& rng) const {
    if (ego.ok) {
      const auto& a = ego.warp.params;
      double x, y;
      // The common models inline (Warp::map is out of line and switches per call: ~15 % of a
      // step measured in bench_filter); the others go through map.
      switch (ego.warp.model) {
        case WarpModelKind::Affine:
          x = a[0] * s.x + a[1] * s.y + a[2];
          y = a[3] * s.x + a[4] * s.y + a[5];
          break;
        case WarpModelKind::Similarity:
          x = a[0] * s.x - a[1] * s.y + a[2];
          y = a[1] * s.x + a[0] * s.y + a[3];
          break;
        default: {
          const cv::Point2d p = ego.warp.map(cv::Point2d(s.x, s.y));
          x = p.x, y = p.y;
        }
      }
      const cv::Matx33d& H = ego.warp.H_cur_prev;
      const double vx = H(0, 0) * s.vx + H(0, 1) * s.vy;
      const double vy = H(1, 0) * s.vx + H(1, 1) * s.vy;
      s.x = static_cast<float>(x);
      s.y = static_cast<float>(y);
      s.vx = static_cast<float>(vx);
      s.vy = static_cast<float>(vy);
    }
    s.x += s.vx + position_noise_ * rng.normal();
    s.y += s.vy + position_noise_ * rng.normal();
    s.vx = damping_ * s.vx + velocity_noise_ * rng.normal();
    s.vy = damping_ * s.vy + velocity_noise_ * rng.normal();
  }

  [[nodiscard]] float likelihood(const State& s, const MotionEvidence& ev) const {
    double mean = 0.0;
    const int cols = ev.diff.cols, rows = ev.diff.rows;
    // Inside the frame (pixel centres at integers, so pixel i covers [i - 0.5, i + 0.5)).
    if (s.x >= -0.5f && s.y >= -0.5f && s.x < static_cast<float>(cols) - 0.5f && s.y < static_cast<float>(rows) - 0.5f) {
      const int cx = static_cast<int>(s.x + 0.5f), cy = static_cast<int>(s.y + 0.5f);  // >= 0: truncation rounds
      // The window mean of MotionEvidence::window_mean, inlined (an out-of-line call per
      // particle cost ~5 % of a step).
      const int x0 = std::max(cx - half_, 0), y0 = std::max(cy - half_, 0);
      const int x1 = std::min(cx - half_ + window_, cols), y1 = std::min(cy - half_ + window_, rows);
      const auto* top = ev.integral.ptr<double>(y0);
      const auto* bottom = ev.integral.ptr<double>(y1);
      const double sum = bottom[x1] - bottom[x0] - top[x1] + top[x0];
      const int area = (x1 - x0) * (y1 - y0);
      mean = area == full_area_ ? sum * inv_area_ : sum / static_cast<double>(area);
    }
    const double v = mean + floor_;
    if (power_ == 2.0) return static_cast<float>(v * v);
    if (power_ == 1.0) return static_cast<float>(v);
    return static_cast<float>(std::pow(v, power_));
  }

  [[nodiscard]] std::uint64_t bin(const State& s) const {
    auto cell = [](float v, float inv) {
      // Clamped (NaN to the low end) so the cast is defined for any accepted bin size and any
      // noise: a particle 32768 cells away shares its bin with farther ones, which the 16-bit
      // key does anyway.
      float q = v * inv;
      q = q > -32768.0f ? (q < 32767.0f ? q : 32767.0f) : -32768.0f;
      auto i = static_cast<std::int32_t>(q);
      i -= static_cast<std::int32_t>(q < static_cast<float>(i));  // floor without a libm call
      return static_cast<std::uint64_t>(static_cast<std::uint16_t>(i + 32768));
    };
    return cell(s.x, inv_bin_) | cell(s.y, inv_bin_) << 16 | cell(s.vx, inv_bin_v_) << 32 | cell(s.vy, inv_bin_v_) << 48;
  }

  /// Rng draws one spawn_at takes (two normals); lets the filter inject in parallel.
  static constexpr int spawn_draws = 2;
  [[nodiscard]] State spawn_at(cv::Point2f p, Rng& rng) const {
    for (const SpawnHint& h : hints_) {
      if (h.box.contains(p)) {
        return {p.x, p.y, h.velocity.x + velocity_noise_ * rng.normal(), h.velocity.y + velocity_noise_ * rng.normal()};
      }
    }
    return {p.x, p.y, spawn_velocity_ * rng.normal(), spawn_velocity_ * rng.normal()};
  }

  /// Velocities for the next injection (see the class); replaces the previous hints.
  void set_spawn_hints(std::span<const SpawnHint> hints) { hints_.assign(hints.begin(), hints.end()); }

  /// Position of a state in the frame (lets the filter balance its modes).
  [[nodiscard]] static cv::Point2f position(const State& s) { return {s.x, s.y}; }

  /// Std of a spawned particle's velocity components, pixels per frame.
  [[nodiscard]] float spawn_velocity() const { return spawn_velocity_; }

 private:
  float position_noise_, velocity_noise_, damping_, spawn_velocity_;
  int window_, half_;
  long long full_area_;  ///< window_^2 in 64 bits: the window may exceed any frame.
  double floor_, power_, inv_area_;
  float inv_bin_, inv_bin_v_;
  std::vector<SpawnHint> hints_;
};

static_assert(ParticleModel<PositionVelocityModel>);

/// The filter of the default model.
using DefaultParticleFilter = AdaptiveParticleFilter<PositionVelocityModel>;
extern template class AdaptiveParticleFilter<PositionVelocityModel>;

/// The default filter for `config` (validates it; throws ConfigError naming the key).
[[nodiscard]] DefaultParticleFilter make_default_filter(const ParticleFilterConfig& config);

/// The filter's particles with their weights, written into `out` (its capacity is reused).
void to_particles(const DefaultParticleFilter& filter, std::vector<Particle>& out);
/// The filter's particles with their weights.
[[nodiscard]] std::vector<Particle> to_particles(const DefaultParticleFilter& filter);

}  // namespace egotrack
