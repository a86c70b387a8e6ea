#pragma once
/// @file particle_filter.hpp
/// Jung & Sukhatme's adaptive particle filter (ego-motion report 3.2, Eq. 7-9) with KLD-sampling
/// (Fox 2003), as a template over a motion/measurement model.
///
/// One `step()` per frame: resample the previous generation systematically, with the
/// count chosen by the KLD bound; inject a share of fresh particles drawn from the
/// difference image and uniformly; carry the resampled particles through the ego-motion and
/// the model's motion (Eq. 8); weight every particle by the model's likelihood (Eq. 9).
/// Resampling is planned serially (which source each new particle copies, and the KLD count);
/// then one parallel pass over fixed chunks of particles copies, predicts, injects and
/// weights them, each chunk with its own random stream seeded from (seed, generation, chunk
/// index), and the injection on exactly the numbers a serial pass would draw, so a given seed
/// gives byte-identical particles on any number of threads.

#include <algorithm>
#include <bit>
#include <cmath>
#include <concepts>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include <opencv2/core.hpp>
#include <tbb/blocked_range.h>
#include <tbb/partitioner.h>

#include "egotrack/tracking/config.hpp"
#include "egotrack/core/error.hpp"
#include "egotrack/core/parallel.hpp"
#include "egotrack/core/types.hpp"

namespace egotrack {

/// A small, fast, splittable random stream (SplitMix64). Streams are derived from
/// (seed, generation, index) by hashing, so any chunk's numbers are reproducible without
/// knowing which thread drew them.
class Rng {
 public:
  explicit Rng(std::uint64_t state) : state_(state) {}

  /// The stream of chunk `index` in generation `generation` of a filter seeded with `seed`.
  [[nodiscard]] static Rng stream(std::uint64_t seed, std::uint64_t generation, std::uint64_t index);

  /// The SplitMix64 finaliser: a bijective 64-bit mix.
  [[nodiscard]] static constexpr std::uint64_t mix(std::uint64_t z) {
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    return z ^ (z >> 31);
  }

  /// Skips the next k draws of next(): O(1), the stream is a counter (what lets a range of
  /// draws be taken on another thread with the same numbers).
  void discard(std::uint64_t k) { state_ += k * 0x9e3779b97f4a7c15ULL; }

  /// 64 random bits.
  std::uint64_t next() {
    state_ += 0x9e3779b97f4a7c15ULL;
    return mix(state_);
  }
  /// Uniform in [0, 1), 24-bit resolution.
  float uniform() { return static_cast<float>(next() >> 40) * 0x1.0p-24f; }
  /// Uniform in [0, 1), 53-bit resolution.
  double uniform_double() { return static_cast<double>(next() >> 11) * 0x1.0p-53; }
  /// Standard normal deviate, approximated by the Irwin-Hall sum of four 16-bit uniforms
  /// from one 64-bit draw. Why: about 10x cheaper than Box-Muller (no log/sin), and its
  /// bounded tails (|z| < 3.47) are harmless for diffusion noise.
  float normal() {
    const std::uint64_t r = next();
    const std::uint64_t sum = (r & 0xffffU) + ((r >> 16) & 0xffffU) + ((r >> 32) & 0xffffU) + (r >> 48);
    // Sum of 4 U[0,1) has mean 2 and variance 1/3.
    return (static_cast<float>(sum) * 0x1.0p-16f - 2.0f + 2.0f * 0x1.0p-16f) * 1.7320508f;
  }

 private:
  std::uint64_t state_;
};

/// The standard normal quantile: z with Phi(z) = p. Precondition: 0 < p < 1 (throws
/// std::invalid_argument otherwise). Safeguarded Newton on erfc, accurate to ~1e-12.
[[nodiscard]] double normal_quantile(double p);

/// Fox's KLD-sampling bound: the number of particles such that, with probability 1 - delta,
/// the KL divergence between the sample-based and the true posterior stays below epsilon,
/// when the particles occupy k bins:
///   n = (k-1)/(2 epsilon) * (1 - 2/(9(k-1)) + sqrt(2/(9(k-1))) z_{1-delta})^3,
/// z_{1-delta} the normal quantile (not 0.99, amcl's known bug). Returns 0 for k <= 1 (one
/// bin needs no spread; callers clamp to n_min). Preconditions: 0 < epsilon, 0 < delta < 1.
[[nodiscard]] double kld_bound(int k, double epsilon, double delta);

/// Draws positions with probability proportional to the evidence: the difference image is
/// summarised on a coarse grid of cells of max(min_cell, rows / 60) pixels (cell mean raised
/// to `power`, the
/// likelihood's sharpening, so the proposal resembles the posterior), and a position is a
/// cell drawn from the cumulative sum followed by a uniform offset inside the cell.
/// Buffers are reused across frames of one size.
class EvidenceSampler {
 public:
  /// Preconditions: min_cell >= 1, power > 0.
  explicit EvidenceSampler(int min_cell = 4, double power = 1.0);

  /// Rebuilds the distribution from `evidence` (needs `integral`). Returns whether it holds
  /// any mass; when it does not, sample() must not be called.
  bool build(const MotionEvidence& evidence);
  /// True when the last build found no evidence (or build was never called).
  [[nodiscard]] bool empty() const { return total_ <= 0.0; }
  /// A position inside the frame, drawn from the evidence. Precondition: !empty().
  [[nodiscard]] cv::Point2f sample(Rng& rng) const;
  /// Appends `count` positions drawn systematically (one comb of `count` teeth over the
  /// cumulative mass, a merge walk instead of a binary search per draw: O(cells + count) and
  /// branch-predictable; measured 11 % of a 20k-particle step before), each with a uniform
  /// offset inside its cell. Takes 1 + 2 count draws of rng, in that order whatever the thread
  /// count (ranges of the comb are walked in parallel, each from a binary search and its own
  /// offset into the stream). Precondition: !empty().
  void draw(std::size_t count, Rng& rng, std::vector<cv::Point2f>& out);
  /// The same draw in pieces, for callers that parallelise it with other work: comb() takes
  /// the comb's offset from rng (one draw) and lays its `count` teeth; walk_comb() then gives
  /// the positions of teeth [begin, end) as sink(j, position), taking two draws per tooth
  /// from `rng`, which must be the stream after comb() moved on by 2 begin draws.
  /// Preconditions: !empty(); begin < end <= count of the last comb().
  void comb(std::size_t count, Rng& rng);
  template <class Sink>
  void walk_comb(std::size_t begin, std::size_t end, Rng& rng, Sink&& sink) const {
    auto idx = static_cast<std::size_t>(std::upper_bound(cdf_.begin(), cdf_.end(), teeth_[begin]) - cdf_.begin());
    const std::size_t last = cdf_.size() - 1;
    idx = std::min(idx, last);
    const auto cell = static_cast<float>(cell_);
    const auto cols = static_cast<std::size_t>(grid_cols_);
    for (std::size_t j = begin; j != end; ++j) {
      while (idx < last && cdf_[idx] <= teeth_[j]) ++idx;  // the first cell whose mass passes the tooth
      const auto gx = static_cast<int>(idx % cols), gy = static_cast<int>(idx / cols);
      const float x = static_cast<float>(gx * cell_) + rng.uniform() * cell - 0.5f;
      const float y = static_cast<float>(gy * cell_) + rng.uniform() * cell - 0.5f;
      sink(j, cv::Point2f(std::min(x, xmax_), std::min(y, ymax_)));
    }
  }
  /// Frame size of the last build.
  [[nodiscard]] cv::Size frame_size() const { return size_; }

 private:
  int min_cell_, cell_;
  double power_;
  cv::Size size_;
  int grid_cols_ = 0, grid_rows_ = 0;
  std::vector<double> cdf_;  // inclusive cumulative mass per grid cell, row-major
  std::vector<double> teeth_;  // the comb of the last draw
  double total_ = 0.0;
  float xmax_ = 0, ymax_ = 0;  // largest positions inside the frame
};

/// What a particle model provides to the filter.
/// - `State`: one particle's state, trivially copyable (the filter copies it in bulk);
/// - `predict(s, ego, rng)`: carry s through the ego-motion of the frame (ego.ok false:
///   identity), then through the model's own motion with noise from rng;
/// - `likelihood(s, evidence)`: the unnormalised, positive weight of s (Eq. 9);
/// - `bin(s)`: the KLD histogram bin of s, as a 64-bit key;
/// - `spawn_at(position, rng)`: a fresh state at a position the filter drew for injection
///   (from the evidence, or uniformly over the frame); the model supplies the rest (velocity).
/// Optional: `position(s)` -> cv::Point2f enables ParticleFilterConfig::mode_balance;
/// `static constexpr int spawn_draws`, the number of rng.next() calls one spawn_at makes
/// (exactly), lets injection run in parallel with the serial random numbers.
/// Calls on one model object may run concurrently: all of them must be const-thread-safe.
template <class M>
concept ParticleModel =
    std::copy_constructible<M> && std::is_trivially_copyable_v<typename M::State> &&
    requires(const M& m, typename M::State& s, const typename M::State& cs, const EgoMotion& ego,
             const MotionEvidence& ev, cv::Point2f position, Rng& rng) {
      { m.predict(s, ego, rng) } -> std::same_as<void>;
      { m.likelihood(cs, ev) } -> std::convertible_to<float>;
      { m.bin(cs) } -> std::convertible_to<std::uint64_t>;
      { m.spawn_at(position, rng) } -> std::same_as<typename M::State>;
    };

/// The adaptive (KLD-sampling) particle filter over a model.
///
/// Invariants after every step: size() in [n_min, n_max] (n_max on the first step);
/// weights() are finite, non-negative and sum to 1. Memory for n_max particles is allocated
/// on construction; steps allocate nothing in steady state (besides TBB's task objects).
template <ParticleModel Model>
class AdaptiveParticleFilter {
 public:
  using State = typename Model::State;

  /// Validates `config` (throws ConfigError naming the key) and reserves n_max particles.
  AdaptiveParticleFilter(Model model, const ParticleFilterConfig& config)
      : model_(std::move(model)), config_((validate(config), config)) {
    const auto n_max = static_cast<std::size_t>(config_.n_max);
    for (auto* v : {&states_, &next_, &spawned_}) v->reserve(n_max);
    weights_.reserve(n_max);
    bin_keys_.reserve(n_max);
    drawn_keys_.reserve(n_max);
    cum_.reserve(n_max);
    mark_.reserve(n_max + 1);
    const auto chunks = (n_max + chunk_size() - 1) / chunk_size();
    chunk_sums_.assign(chunks, 0.0);
    chunk_source_.reserve(chunks);
    const std::size_t slots = std::bit_ceil(std::max<std::size_t>(2 * n_max, 64));
    bin_table_.assign(slots, BinSlot{});
    bin_shift_ = 64 - std::countr_zero(slots);
  }

  /// Advances the filter by one frame. `ego` maps the previous frame onto the current one;
  /// `evidence` is the current frame's difference image. When `evidence.trusted` is false the
  /// particles are only predicted and the weights are kept (no resampling, no injection).
  /// Throws InputError when the evidence lacks a CV_32F diff or a matching CV_64F integral.
  void step(const EgoMotion& ego, const MotionEvidence& evidence) {
    check(evidence);
    if (states_.empty()) {
      initialise(evidence);
    } else if (!evidence.trusted) {
      run_generation(ego, evidence, Source::in_place, states_.size(), states_.size(), /*weigh=*/false);
    } else {
      const auto [n, n_resampled] = resample(evidence);
      run_generation(ego, evidence, Source::resampled, n, n_resampled, /*weigh=*/true);
    }
    ++generation_;
  }

  /// Forgets all particles; the next step starts afresh from a uniform set.
  void reset() {
    states_.clear();
    weights_.clear();
    occupied_bins_ = 0;
  }

  /// The current particles (empty before the first step).
  [[nodiscard]] std::span<const State> states() const { return states_; }
  /// Their normalised weights (sum 1), index-aligned with states().
  [[nodiscard]] std::span<const float> weights() const { return weights_; }
  [[nodiscard]] std::size_t size() const { return states_.size(); }
  /// KLD bins occupied by the set the last resampling drew (what set the particle count).
  [[nodiscard]] int occupied_bins() const { return occupied_bins_; }
  /// Steps taken so far.
  [[nodiscard]] std::uint64_t generation() const { return generation_; }
  [[nodiscard]] const Model& model() const { return model_; }
  /// The model, to change its per-frame inputs between steps (e.g. spawn hints).
  [[nodiscard]] Model& model() { return model_; }
  [[nodiscard]] const ParticleFilterConfig& config() const { return config_; }

 private:
  struct BinSlot {  // key and stamp side by side: one cache line per probe
    std::uint64_t key = 0;
    std::uint32_t stamp = 0;
  };
  // Where the first particles of a new generation come from: resampled from states_ (through
  // mark_ and chunk_source_), states_ themselves predicted in place, or nowhere (every
  // particle injected).
  enum class Source { resampled, in_place, none };
  static constexpr bool kParallelSpawn = requires { { Model::spawn_draws } -> std::convertible_to<int>; };

  // Random streams of one generation: chunks use their own index; these never collide.
  static constexpr std::uint64_t kInjectStream = 0xffff'ffff'0000'0001ULL;
  static constexpr std::uint64_t kResampleStream = 0xffff'ffff'0000'0002ULL;

  [[nodiscard]] std::size_t chunk_size() const { return static_cast<std::size_t>(config_.chunk); }

  // Messages by std::to_string: the formatting library egotrack uses inside is a private
  // dependency, and a public header must not need it.
  static void check(const MotionEvidence& ev) {
    if (ev.diff.empty() || ev.diff.type() != CV_32F) {
      throw InputError("motion evidence of frame " + std::to_string(ev.frame) +
                       ": diff must be a non-empty CV_32F image");
    }
    if (ev.integral.type() != CV_64F || ev.integral.rows != ev.diff.rows + 1 || ev.integral.cols != ev.diff.cols + 1) {
      throw InputError("motion evidence of frame " + std::to_string(ev.frame) + ": integral must be CV_64F of " +
                       std::to_string(ev.diff.cols + 1) + "x" + std::to_string(ev.diff.rows + 1));
    }
  }

  [[nodiscard]] std::size_t clamp_count(double n) const {
    const double lo = config_.n_min, hi = config_.n_max;
    return static_cast<std::size_t>(std::clamp(std::ceil(n), lo, hi));
  }

  // Plans the injection of `count` fresh particles: the evidence share of them at positions
  // drawn from I_d (systematically, see EvidenceSampler::comb; `evidence_built` says
  // sampler_.build(ev) found mass), the rest at uniform positions.
  // All from one stream, in this order: the evidence positions, one spawn_at per evidence
  // position, then (two uniforms, spawn_at) per uniform particle. spawn_range() then makes any
  // range of them; with the model's spawn_draws on a copy of the stream moved to the range's
  // offset (so ranges can be made in parallel and equal the serial particles), without it
  // from the particles made here, serially.
  void plan_spawn(std::size_t count, double evidence_share, double uniform_share, const MotionEvidence& ev,
                  bool evidence_built) {
    Rng rng = Rng::stream(config_.seed, generation_, kInjectStream);
    const double share = evidence_share + uniform_share;
    spawn_evidence_ = 0;
    if (count > 0 && evidence_share > 0.0 && share > 0.0 && evidence_built) {
      spawn_evidence_ =
          std::min(count, static_cast<std::size_t>(std::lround(static_cast<double>(count) * evidence_share / share)));
    }
    const cv::Size size = ev.size();
    spawn_width_ = static_cast<float>(size.width);
    spawn_height_ = static_cast<float>(size.height);
    if constexpr (kParallelSpawn) {
      if (spawn_evidence_ > 0) sampler_.comb(spawn_evidence_, rng);
      spawn_positions_ = rng;  // tooth j: draws 2j, 2j + 1 of this
      spawn_rng_ = rng;
      spawn_rng_.discard(2 * spawn_evidence_);  // then spawn_at of evidence particle j: draws j D ..
    } else {
      positions_.clear();
      spawned_.clear();
      if (spawn_evidence_ > 0) sampler_.draw(spawn_evidence_, rng, positions_);
      for (const auto& p : positions_) spawned_.push_back(model_.spawn_at(p, rng));
      for (std::size_t i = spawn_evidence_; i < count; ++i) {
        const cv::Point2f p = uniform_position(rng);
        spawned_.push_back(model_.spawn_at(p, rng));
      }
    }
  }

  // A uniform injection position over the frame of the last plan_spawn(): two draws in a
  // sequenced order (the serial and the parallel injection must draw the same numbers). y
  // first: the two copies this replaces drew inside one constructor call, whose argument
  // order C++ leaves unspecified; g++ drew y first, so the particles stay as they were.
  cv::Point2f uniform_position(Rng& rng) const {
    const float y = rng.uniform() * spawn_height_ - 0.5f;
    const float x = rng.uniform() * spawn_width_ - 0.5f;
    return {x, y};
  }

  // Injected particles [begin, end) of the last plan_spawn(), into dst[0, end - begin).
  void spawn_range(std::size_t begin, std::size_t end, State* dst) const {
    if constexpr (kParallelSpawn) {
      constexpr std::uint64_t draws = Model::spawn_draws;
      const std::size_t n_ev = spawn_evidence_;
      std::size_t j = begin;
      Rng local = spawn_rng_;
      local.discard(std::min(j, n_ev) * draws + (j > n_ev ? (j - n_ev) * (2 + draws) : 0));
      if (j < n_ev) {
        const std::size_t stop = std::min(end, n_ev);
        Rng at = spawn_positions_;
        at.discard(2 * j);
        sampler_.walk_comb(j, stop, at, [&](std::size_t k, cv::Point2f p) { dst[k - begin] = model_.spawn_at(p, local); });
        j = stop;
      }
      for (; j < end; ++j) {
        const cv::Point2f p = uniform_position(local);
        dst[j - begin] = model_.spawn_at(p, local);
      }
    } else {
      std::copy(spawned_.begin() + static_cast<std::ptrdiff_t>(begin),
                spawned_.begin() + static_cast<std::ptrdiff_t>(end), dst);
    }
  }

  void initialise(const MotionEvidence& ev) {
    // The first set is uniform (as in the ego-motion report), plus the evidence share drawn from
    // I_d so a first frame that already shows motion is covered.
    const auto n = static_cast<std::size_t>(config_.n_max);
    const bool built = config_.inject_evidence > 0.0 && ev.trusted && sampler_.build(ev);
    plan_spawn(n, config_.inject_evidence, 1.0 - config_.inject_evidence, ev, built);
    if (!ev.trusted) weights_.assign(n, 1.0f / static_cast<float>(n));
    run_generation(EgoMotion{}, ev, Source::none, n, 0, /*weigh=*/ev.trusted);
  }

  // The systematic (low-variance) resampling of n teeth: plans which source each tooth draws
  // (read off in run_generation), and counts the distinct KLD bins of the drawn sources
  // (each drawn source's key inserted once, into an open-addressing table whose slots are
  // stamped per pass instead of cleared). Returns the bin count.
  //
  // Tooth j sits at (u0 + j) / n and draws the first source whose cumulative weight passes
  // it, so source i draws the teeth [T(cum_i), T(cum_i+1)) with T(x) = ceil(x n - u0). One
  // branch-free pass over the sources marks where each range starts (mark_[T] = i + 1) and
  // notes the source of each chunk's first tooth; the running maximum of the marks over a
  // chunk's teeth then gives their sources, in the parallel pass. Why: the merge walk this
  // replaces (advance the source while its cumulative weight is below the tooth)
  // mispredicted about once per tooth and took 130 us of a 20k-particle step, all serial.
  // The bin count stays serial: a parallel one (shared CAS table; per-partition tables) was
  // no faster on two idle cores and 1.5x slower when another process held one core.
  int resample_counting(std::size_t n, double u0) {
    n_resampled_ = n;
    if (n == 0) return 0;
    const std::size_t count = states_.size(), cs = chunk_size();
    mark_.assign(n + 1, 0);
    drawn_keys_.resize(count);
    std::uint32_t* mark = mark_.data();
    std::uint64_t* drawn = drawn_keys_.data();
    chunk_source_.resize((n + cs - 1) / cs);
    std::uint32_t* first = chunk_source_.data();
    std::size_t boundary = 0, chunk = 0;  // the next chunk's first tooth
    const std::uint64_t* keys = bin_keys_.data();
    const double* cum = cum_.data();
    const double scale = weight_scale_ * static_cast<double>(n);  // cumulative weight in teeth
    const auto teeth = static_cast<std::int64_t>(n);
    std::int64_t lo = 0;  // T of the source's lower edge
    std::size_t m = 0;
    double base = 0.0;    // weight of the chunks before this one
    for (std::size_t c = 0, begin = 0; begin < count; ++c, begin += cs) {
      const std::size_t end = std::min(count, begin + cs);
      for (std::size_t i = begin; i < end; ++i) {
        // Monotone in i (weights are non-negative, and base + cum is the same running sum),
        // so no clamp against the previous T: that chain cost a third of this loop.
        const double v = (base + cum[i]) * scale - u0;  // > -1
        auto t = static_cast<std::int64_t>(v);
        t += static_cast<std::int64_t>(static_cast<double>(t) < v);  // ceil, no libm call
        t = std::min(t, teeth);
        mark[t] = static_cast<std::uint32_t>(i + 1);  // source i + 1 starts at tooth t (last write wins)
        drawn[m] = keys[i];
        m += static_cast<std::size_t>(t > lo);  // kept when source i draws a tooth
        lo = t;
        for (; static_cast<std::int64_t>(boundary) < t; boundary += cs) first[chunk++] = static_cast<std::uint32_t>(i);
      }
      base += chunk_sums_[c];
    }
    // Teeth past the last cumulative weight (rounding) draw the last source.
    for (; chunk < chunk_source_.size(); ++chunk) first[chunk] = static_cast<std::uint32_t>(count - 1);
    if (++stamp_ == 0) {  // wrapped: clear stamps once every 2^32 passes
      for (auto& slot : bin_table_) slot.stamp = 0;
      stamp_ = 1;
    }
    int k = 0;
    for (std::size_t d = 0; d < m; ++d) k += insert_bin(drawn[d]) ? 1 : 0;
    return k;
  }

  // Inserts a bin key into the table of the current pass; true when it was not there yet.
  bool insert_bin(std::uint64_t key) {
    const std::size_t mask = bin_table_.size() - 1;
    // Fibonacci hashing: one multiply (the keys are packed small integers); measured 10 us
    // less per 20k-particle step than the SplitMix finaliser.
    for (std::size_t slot = (key * 0x9e3779b97f4a7c15ULL) >> bin_shift_;; slot = (slot + 1) & mask) {
      BinSlot& b = bin_table_[slot];
      if (b.stamp != stamp_) {
        b = {key, stamp_};
        return true;
      }
      if (b.key == key) return false;
    }
  }

  // Count of injected particles in a generation of n.
  [[nodiscard]] std::size_t injected(std::size_t n) const {
    const auto n_ev = static_cast<std::size_t>(std::lround(static_cast<double>(n) * config_.inject_evidence));
    const auto n_un = static_cast<std::size_t>(std::lround(static_cast<double>(n) * config_.inject_uniform));
    return std::min(n, n_ev + n_un);
  }

  // cum_ and chunk_sums_ from weights_ as they are (after the weights changed outside
  // run_generation): per chunk, the running sum of its weights, and each chunk's total.
  void cumulate_weights() {
    const std::size_t n = weights_.size(), cs = chunk_size();
    cum_.resize(n);
    for (std::size_t c = 0, begin = 0; begin < n; ++c, begin += cs) {
      double sum = 0.0;
      for (std::size_t i = begin; i < std::min(n, begin + cs); ++i) cum_[i] = (sum += weights_[i]);
      chunk_sums_[c] = sum;
    }
    weight_scale_ = 1.0;
  }

  // Mode balance: components of an occupancy grid (cells of bin_size, occupied at half the
  // mean particle weight, 8-connected) are the modes; a mode of mass M is rescaled to M^alpha.
  // Why: one particle set on several objects collapses onto the strongest (its weight ratio
  // compounds every frame); tempering the modes' masses keeps weaker objects populated while
  // leaving the weights inside each mode as they were.
  void balance_modes(cv::Size frame) {
    const double cell = config_.bin_size;
    const int cols = std::max(1, static_cast<int>(std::ceil(frame.width / cell)));
    const int rows = std::max(1, static_cast<int>(std::ceil(frame.height / cell)));
    const auto cells = static_cast<std::size_t>(cols) * rows;
    mode_weight_.assign(cells, 0.0);  // reuses capacity after the first frame
    mode_label_.assign(cells, -1);
    mode_cell_.resize(states_.size());
    const double inv = 1.0 / cell;
    for (std::size_t i = 0; i < states_.size(); ++i) {
      const cv::Point2f p = model_.position(states_[i]);
      const double gx = (p.x + 0.5) * inv, gy = (p.y + 0.5) * inv;
      mode_cell_[i] = -1;
      if (!(gx >= 0.0 && gy >= 0.0 && gx < cols && gy < rows)) continue;
      const int c = static_cast<int>(gy) * cols + static_cast<int>(gx);
      mode_cell_[i] = c;
      mode_weight_[static_cast<std::size_t>(c)] += weights_[i];
    }
    const double occupied = 0.5 / static_cast<double>(states_.size());
    int labels = 0;
    mode_mass_.clear();
    for (std::size_t c0 = 0; c0 < cells; ++c0) {
      if (mode_label_[c0] != -1 || mode_weight_[c0] < occupied) continue;
      mode_label_[c0] = labels;
      double mass = 0.0;
      mode_stack_.push_back(static_cast<int>(c0));
      while (!mode_stack_.empty()) {
        const int c = mode_stack_.back();
        mode_stack_.pop_back();
        mass += mode_weight_[static_cast<std::size_t>(c)];
        const int cx = c % cols, cy = c / cols;
        for (int dy = -1; dy <= 1; ++dy) {
          for (int dx = -1; dx <= 1; ++dx) {
            const int nx = cx + dx, ny = cy + dy;
            if (nx < 0 || ny < 0 || nx >= cols || ny >= rows) continue;
            const auto n = static_cast<std::size_t>(ny * cols + nx);
            if (mode_label_[n] != -1 || mode_weight_[n] < occupied) continue;
            mode_label_[n] = labels;
            mode_stack_.push_back(static_cast<int>(n));
          }
        }
      }
      mode_mass_.push_back(mass > 0.0 ? std::pow(mass, config_.mode_balance - 1.0) : 1.0);
      ++labels;
    }
    double total = 0.0;
    for (std::size_t i = 0; i < states_.size(); ++i) {
      const int c = mode_cell_[i];
      const int l = c < 0 ? -1 : mode_label_[static_cast<std::size_t>(c)];
      if (l >= 0) weights_[i] = static_cast<float>(weights_[i] * mode_mass_[static_cast<std::size_t>(l)]);
      total += weights_[i];
    }
    if (!(total > 0.0) || !std::isfinite(total)) return;
    const auto scale = static_cast<float>(1.0 / total);
    for (auto& w : weights_) w *= scale;
  }


  // KLD-sampling with systematic resampling: plans the resampling and the injection. Returns the
  // new generation's size and how many of it are resampled (the first ones).
  std::pair<std::size_t, std::size_t> resample(const MotionEvidence& ev) {
    Rng rng = Rng::stream(config_.seed, generation_, kResampleStream);
    const double u0 = rng.uniform_double();
    if constexpr (requires(const State& st) { { model_.position(st) } -> std::convertible_to<cv::Point2f>; }) {
      if (config_.mode_balance < 1.0) {
        balance_modes(ev.size());
        cumulate_weights();
      }
    }
    // KLD: the generation's count n must reach the bound of the bins its resampled draws
    // occupy. A systematic comb is ordered by source and cannot be cut short, so iterate from
    // the last count: draw, count bins, and redraw with the bound while it asks for more (or
    // for at least 10 % fewer: the hysteresis saves a redraw on most frames).
    std::size_t n = clamp_count(static_cast<double>(states_.size()));
    auto count = [&] {
      for (int iter = 0;; ++iter) {
        occupied_bins_ = resample_counting(n - injected(n), u0);
        const std::size_t bound = clamp_count(kld_bound(occupied_bins_, config_.kld_epsilon, config_.kld_delta));
        const bool grow = bound > n, shrink = 10 * bound < 9 * n;
        if ((!grow && !shrink) || iter == 8) return;
        n = bound;
        if (shrink) {  // a smaller comb hits a subset of the bins: its bound is met too
          occupied_bins_ = resample_counting(n - injected(n), u0);
          return;
        }
      }
    };
    // The evidence grid of the injection does not depend on the count: it is built on the
    // other thread meanwhile. Why: besides its ~17 us, the worker is then awake when the
    // parallel pass starts (measured 366 -> 325 us per 20k-particle step on two threads).
    bool built = false;
    if (config_.inject_evidence > 0.0) {
      parallel::invoke(count, [&] { built = sampler_.build(ev); });
    } else {
      count();
    }
    const std::size_t n_res = n_resampled_;
    plan_spawn(n - n_res, config_.inject_evidence, config_.inject_uniform, ev, built);
    return {n, n_res};
  }

  // Makes a generation of n particles in one parallel pass over fixed chunks, each with its
  // own stream: particles [0, n_from) come from `source` and are predicted (Eq. 8), the rest
  // are the planned injection; then every particle's KLD bin and, when weigh, its weight
  // (Eq. 9), the per-chunk running sums of the weights for the next resampling, and the
  // normalisation. One region per step: each extra one cost ~20 us of waking the worker.
  void run_generation(const EgoMotion& ego, const MotionEvidence& ev, Source source, std::size_t n,
                      std::size_t n_from, bool weigh) {
    const std::size_t cs = chunk_size();
    const std::size_t chunks = (n + cs - 1) / cs;
    std::vector<State>& out = source == Source::resampled ? next_ : states_;
    out.resize(n);  // no construction in steady state: the buffers hold earlier generations
    weights_.resize(n);
    bin_keys_.resize(n);
    cum_.resize(n);
    State* dst = out.data();
    const State* from = states_.data();
    const std::uint32_t* mark = mark_.data();
    const std::uint32_t* first = chunk_source_.data();
    const auto last = static_cast<std::uint32_t>(states_.size() - 1);
    float* weights = weights_.data();
    double* cum = cum_.data();
    double* sums = chunk_sums_.data();
    std::uint64_t* keys = bin_keys_.data();
    const Model& model = model_;
    const std::uint64_t seed = config_.seed, gen = generation_;
    parallel::for_range(
        tbb::blocked_range<std::size_t>(0, chunks, 1),
        [&](const tbb::blocked_range<std::size_t>& r) {
          for (std::size_t c = r.begin(); c != r.end(); ++c) {
            const std::size_t begin = c * cs, end = std::min(n, begin + cs);
            const std::size_t mid = std::clamp(n_from, begin, end);
            if (source != Source::none) {
              Rng rng = Rng::stream(seed, gen, c);
              if (source == Source::resampled && begin < mid) {
                std::uint32_t s = first[c];  // the source of tooth i: the running maximum of the marks
                for (std::size_t i = begin; i < mid; ++i) {
                  s = std::max(s, mark[i]);
                  dst[i] = from[std::min(s, last)];
                }
              }
              for (std::size_t i = begin; i < mid; ++i) model.predict(dst[i], ego, rng);
            }
            if (mid < end) spawn_range(mid - n_from, end - n_from, dst + mid);
            for (std::size_t i = begin; i < end; ++i) keys[i] = model.bin(dst[i]);  // for the next resampling
            if (!weigh) continue;
            double sum = 0.0;
            for (std::size_t i = begin; i < end; ++i) {
              const float w = static_cast<float>(model.likelihood(dst[i], ev));
              weights[i] = std::isfinite(w) && w > 0.0f ? w : 0.0f;
              cum[i] = (sum += weights[i]);
            }
            sums[c] = sum;
          }
        },
        tbb::simple_partitioner());
    if (source == Source::resampled) states_.swap(next_);
    if (!weigh) {
      if (source == Source::none) cumulate_weights();
      return;
    }
    double total = 0.0;
    for (std::size_t c = 0; c < chunks; ++c) total += sums[c];  // fixed order: deterministic
    if (!(total > 0.0) || !std::isfinite(total)) {
      std::fill(weights_.begin(), weights_.end(), 1.0f / static_cast<float>(n));
      cumulate_weights();
      return;
    }
    weight_scale_ = 1.0 / total;
    const auto inv = static_cast<float>(weight_scale_);
    for (auto& w : weights_) w *= inv;  // a few us: cheaper serial than another parallel region
  }

  Model model_;
  ParticleFilterConfig config_;
  EvidenceSampler sampler_{4, config_.likelihood_power};  // proposal shaped like Eq. 9's weight
  std::vector<State> states_, next_;
  std::vector<State> spawned_;           // injection of a model without spawn_draws
  std::vector<float> weights_;
  std::vector<std::uint64_t> bin_keys_;  // KLD bins of states_, filled by run_generation
  std::vector<std::uint64_t> drawn_keys_;  // bins of the sources one resampling drew
  std::vector<cv::Point2f> positions_;   // evidence draws of one serial injection
  std::vector<double> cum_;              // per particle: running sum of its chunk's weights
  std::vector<double> chunk_sums_;       // per chunk: its weights' sum (cum_'s scale)
  double weight_scale_ = 1.0;            // cum_ times this: normalised cumulative weight
  std::vector<std::uint32_t> mark_;      // resampling plan: where each source's teeth start,
  std::vector<std::uint32_t> chunk_source_;  // and the source of each chunk's first tooth
  std::size_t n_resampled_ = 0;          // teeth of the plan
  std::vector<BinSlot> bin_table_;
  std::vector<double> mode_weight_, mode_mass_;
  std::vector<int> mode_label_, mode_cell_, mode_stack_;
  std::size_t spawn_evidence_ = 0;       // the planned injection: how many from the evidence
  Rng spawn_positions_{0}, spawn_rng_{0};
  float spawn_width_ = 0, spawn_height_ = 0;
  std::uint32_t stamp_ = 0;
  int bin_shift_ = 0;  // 64 - log2(bin_table_.size())
  int occupied_bins_ = 0;
  std::uint64_t generation_ = 0;
};

}  // namespace egotrack
