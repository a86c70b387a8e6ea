#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <numeric>

#include <opencv2/imgproc.hpp>
#include <tbb/global_control.h>

#include "egotrack/core/error.hpp"
#include "egotrack/tracking/particle_filter.hpp"
#include "egotrack/tracking/particle_model.hpp"

using namespace egotrack;

namespace {

// ---- An independent chi-square quantile: regularised lower incomplete gamma P(a, x)
// (series below a + 1, Lentz continued fraction above), inverted by bisection.
double gamma_p(double a, double x) {
  if (x <= 0.0) return 0.0;
  const double log_prefix = a * std::log(x) - x - std::lgamma(a);
  if (x < a + 1.0) {
    double term = 1.0 / a, sum = term;
    for (int n = 1; n < 100000; ++n) {
      term *= x / (a + n);
      sum += term;
      if (std::abs(term) < std::abs(sum) * 1e-16) break;
    }
    return sum * std::exp(log_prefix);
  }
  // Q(a, x) by the continued fraction, P = 1 - Q.
  const double tiny = 1e-300;
  double b = x + 1.0 - a, c = 1.0 / tiny, d = 1.0 / b, h = d;
  for (int i = 1; i < 100000; ++i) {
    const double an = -i * (i - a);
    b += 2.0;
    d = an * d + b;
    if (std::abs(d) < tiny) d = tiny;
    c = b + an / c;
    if (std::abs(c) < tiny) c = tiny;
    d = 1.0 / d;
    const double delta = d * c;
    h *= delta;
    if (std::abs(delta - 1.0) < 1e-16) break;
  }
  return 1.0 - std::exp(log_prefix) * h;
}

double chi_square_quantile(double dof, double p) {
  double lo = 0.0, hi = dof + 100.0 * std::sqrt(dof) + 100.0;
  for (int i = 0; i < 200; ++i) {
    const double mid = 0.5 * (lo + hi);
    (gamma_p(0.5 * dof, 0.5 * mid) < p ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

// ---- Hand-built motion evidence.
MotionEvidence make_evidence(const cv::Mat& diff, int frame = 1, bool trusted = true) {
  MotionEvidence ev;
  ev.frame = frame;
  ev.trusted = trusted;
  ev.diff = diff;
  ev.valid = cv::Mat(diff.size(), CV_8U, cv::Scalar(255));
  cv::integral(diff, ev.integral, CV_64F);
  return ev;
}

cv::Mat blob_image(cv::Size size, cv::Rect blob, float value = 1.0f) {
  cv::Mat d(size, CV_32F, cv::Scalar(0));
  d(blob & cv::Rect(0, 0, size.width, size.height)).setTo(value);
  return d;
}

EgoMotion identity_ego() {
  EgoMotion e;
  e.ok = true;
  return e;
}

EgoMotion translation_ego(double tx, double ty) {
  EgoMotion e;
  e.ok = true;
  e.warp.params = {1, 0, tx, 0, 1, ty, 0, 0, 0, 0};
  e.warp.H_cur_prev = cv::Matx33d(1, 0, tx, 0, 1, ty, 0, 0, 1);
  return e;
}

double weight_inside(const DefaultParticleFilter& f, cv::Rect2d box) {
  double w = 0.0;
  const auto s = f.states();
  const auto wt = f.weights();
  for (std::size_t i = 0; i < s.size(); ++i) {
    if (box.contains(cv::Point2d(s[i].x, s[i].y))) w += wt[i];
  }
  return w;
}

const cv::Size kSize{320, 240};

}  // namespace

TEST(Kld, NormalQuantileKnownValues) {
  EXPECT_NEAR(normal_quantile(0.99), 2.3263478740408408, 1e-9);
  EXPECT_NEAR(normal_quantile(0.975), 1.959963984540054, 1e-9);
  EXPECT_NEAR(normal_quantile(0.5), 0.0, 1e-12);
  EXPECT_NEAR(normal_quantile(0.01), -2.3263478740408408, 1e-9);
  EXPECT_NEAR(normal_quantile(1e-10), -6.361340902404056, 1e-7);
  EXPECT_THROW((void)normal_quantile(1.0), std::invalid_argument);
}

TEST(Kld, BoundMatchesChiSquareQuantileWithinOnePercent) {
  // Wilson-Hilferty is within 1 % for every k at delta = 0.01 (the default); at delta = 0.05 it
  // is 2.5 % low for k = 2 (one degree of freedom), a property of the formula, so from k = 3.
  for (const double delta : {0.01, 0.05}) {
    for (const double epsilon : {0.05, 0.01}) {
      for (int k = delta < 0.02 ? 2 : 3; k <= 1000; ++k) {
        const double exact = chi_square_quantile(k - 1, 1.0 - delta) / (2.0 * epsilon);
        const double bound = kld_bound(k, epsilon, delta);
        ASSERT_NEAR(bound / exact, 1.0, 0.01) << "k=" << k << " delta=" << delta << " exact=" << exact;
      }
    }
  }
  EXPECT_EQ(kld_bound(1, 0.05, 0.01), 0.0);
  // Sanity of the independent quantile itself: chi2(1 dof, 0.99) = 6.634896601.
  EXPECT_NEAR(chi_square_quantile(1, 0.99), 6.634896601021214, 1e-6);
}

TEST(ParticleFilter, CountFallsOnCompactBlobAndRisesOnSpreadEvidence) {
  ParticleFilterConfig cfg;  // n_min 500, n_max 5000
  auto f = make_default_filter(cfg);
  const auto blob = make_evidence(blob_image(kSize, {150, 100, 16, 16}));
  for (int t = 0; t < 8; ++t) f.step(identity_ego(), blob);
  const std::size_t compact = f.size();
  const int compact_bins = f.occupied_bins();
  std::printf("compact blob: %zu particles, %d bins\n", compact, compact_bins);
  EXPECT_LT(compact, static_cast<std::size_t>(cfg.n_max) / 2) << "one blob should need few particles";

  cv::Mat spread(kSize, CV_32F);
  cv::RNG rng(7);
  rng.fill(spread, cv::RNG::UNIFORM, 0.2, 1.0);
  const auto wide = make_evidence(spread);
  for (int t = 0; t < 4; ++t) f.step(identity_ego(), wide);
  std::printf("spread evidence: %zu particles, %d bins\n", f.size(), f.occupied_bins());
  EXPECT_GT(f.size(), 2 * compact);
  EXPECT_GT(f.occupied_bins(), 2 * compact_bins);
  EXPECT_LE(f.size(), static_cast<std::size_t>(cfg.n_max));

  for (int t = 0; t < 6; ++t) f.step(identity_ego(), blob);
  EXPECT_LT(f.size(), static_cast<std::size_t>(cfg.n_max) / 2) << "and fall again when the evidence gathers";
  EXPECT_GE(f.size(), static_cast<std::size_t>(cfg.n_min));
}

TEST(ParticleFilter, ConcentratesOnMovingBlobWithinFiveFrames) {
  ParticleFilterConfig cfg;
  auto f = make_default_filter(cfg);
  cv::RNG rng(11);
  // Frames 1-4: only faint scattered residue (compensation noise). From frame 5 a 16x16 blob
  // moves 3 px/frame to the right; after 5 frames most of the weight must sit on it.
  const int appear = 5;
  for (int t = 1; t <= appear + 4; ++t) {
    cv::Mat d(kSize, CV_32F);
    rng.fill(d, cv::RNG::UNIFORM, 0.0, 1.0);
    cv::threshold(d, d, 0.97, 0.0, cv::THRESH_TOZERO);  // 3 % of pixels
    d *= 0.3;
    cv::Rect blob(60 + 3 * (t - appear), 120, 16, 16);
    if (t >= appear) d(blob).setTo(1.0f);
    f.step(identity_ego(), make_evidence(d, t));
    if (t == appear + 4) {
      const cv::Rect2d box(blob.x - 4.0, blob.y - 4.0, blob.width + 8.0, blob.height + 8.0);
      EXPECT_GT(weight_inside(f, box), 0.7) << "frame " << t;
    }
  }
}

TEST(ParticleFilter, FollowsEgoMotionWhenPredicting) {
  ParticleFilterConfig cfg;
  cfg.position_noise = 0.0;
  cfg.velocity_noise = 0.0;
  auto f = make_default_filter(cfg);
  const auto ev = make_evidence(blob_image(kSize, {150, 100, 16, 16}));
  f.step(identity_ego(), ev);
  const std::vector<PositionVelocity> before(f.states().begin(), f.states().end());
  auto untrusted = ev;
  untrusted.trusted = false;
  f.step(translation_ego(5.0, -3.0), untrusted);
  ASSERT_EQ(f.size(), before.size());
  for (std::size_t i = 0; i < before.size(); ++i) {
    // Initial velocities are 0 with zero noise, so only the ego-motion moves them.
    ASSERT_NEAR(f.states()[i].x, before[i].x + 5.0f, 1e-3);
    ASSERT_NEAR(f.states()[i].y, before[i].y - 3.0f, 1e-3);
  }
}

TEST(ParticleFilter, SameSeedSameParticlesOnOneAndTwoThreads) {
  ParticleFilterConfig cfg;
  cfg.n_min = 3000;
  cfg.n_max = 6000;
  cfg.chunk = 128;
  auto run = [&](int threads) {
    tbb::global_control gc(tbb::global_control::max_allowed_parallelism, static_cast<std::size_t>(threads));
    auto f = make_default_filter(cfg);
    for (int t = 0; t < 10; ++t) {
      f.step(translation_ego(1.0, 0.5), make_evidence(blob_image(kSize, {40 + 5 * t, 80, 24, 24}), t + 1));
    }
    return std::make_pair(std::vector<PositionVelocity>(f.states().begin(), f.states().end()),
                          std::vector<float>(f.weights().begin(), f.weights().end()));
  };
  const auto one = run(1);
  const auto two = run(2);
  ASSERT_EQ(one.first.size(), two.first.size());
  EXPECT_EQ(0, std::memcmp(one.first.data(), two.first.data(), one.first.size() * sizeof(PositionVelocity)));
  EXPECT_EQ(0, std::memcmp(one.second.data(), two.second.data(), one.second.size() * sizeof(float)));
  // And a different seed gives different particles.
  cfg.seed = 2;
  const auto other = run(2);
  EXPECT_NE(0, std::memcmp(one.first.data(), other.first.data(),
                           std::min(one.first.size(), other.first.size()) * sizeof(PositionVelocity)));
}

// A model that makes resampling visible: particles never move, a particle's weight and KLD
// bin are functions of its (distinct, uniformly drawn) position, so after one resampling
// every particle is a copy of one source, recognisable by its position.
class StillModel {
 public:
  using State = PositionVelocity;
  void predict(State&, const EgoMotion&, Rng&) const {}
  [[nodiscard]] static float weight(const State& s) {
    const auto ix = static_cast<int>(s.x), iy = static_cast<int>(s.y);
    return ix % 7 == 0 ? 0.0f : 1.0f + static_cast<float>(iy % 5) + (ix % 3 == 0 ? 20.0f : 0.0f);
  }
  [[nodiscard]] float likelihood(const State& s, const MotionEvidence&) const { return weight(s); }
  [[nodiscard]] std::uint64_t bin(const State& s) const { return static_cast<std::uint64_t>(s.x) / 16; }
  [[nodiscard]] State spawn_at(cv::Point2f p, Rng&) const { return {p.x, p.y, 0.0f, 0.0f}; }
};

TEST(ParticleFilter, SystematicResamplingGivesEachSourceItsShareWithinOne) {
  // Systematic resampling with n teeth gives source i floor(n w_i) or ceil(n w_i) copies, in
  // source order, none to a weight of 0, and the KLD count is the number of distinct bins of
  // the sources drawn. Counts that are not multiples of the chunk cross chunk boundaries.
  for (const int n : {997, 1500}) {
    ParticleFilterConfig cfg;
    cfg.n_min = cfg.n_max = n;
    cfg.chunk = 64;
    cfg.inject_evidence = cfg.inject_uniform = 0.0;
    AdaptiveParticleFilter<StillModel> f(StillModel{}, cfg);
    const auto ev = make_evidence(blob_image(kSize, {100, 100, 20, 20}), 1);
    f.step(EgoMotion{}, ev);
    const std::vector<PositionVelocity> sources(f.states().begin(), f.states().end());
    const std::vector<float> w(f.weights().begin(), f.weights().end());
    f.step(EgoMotion{}, make_evidence(blob_image(kSize, {100, 100, 20, 20}), 2));
    ASSERT_EQ(f.size(), static_cast<std::size_t>(n));
    std::vector<int> copies(sources.size(), 0);
    std::size_t i = 0;  // copies come in source order
    for (const auto& s : f.states()) {
      while (i < sources.size() && (sources[i].x != s.x || sources[i].y != s.y)) ++i;
      ASSERT_LT(i, sources.size()) << "a particle that is no source, or out of source order";
      ++copies[i];
    }
    std::vector<std::uint64_t> drawn_bins;
    for (std::size_t k = 0; k < sources.size(); ++k) {
      const double share = static_cast<double>(n) * w[k];
      EXPECT_GE(copies[k], std::floor(share - 1e-3)) << "source " << k;
      EXPECT_LE(copies[k], std::ceil(share + 1e-3)) << "source " << k;
      if (w[k] == 0.0f) {
        EXPECT_EQ(copies[k], 0);
      }
      if (copies[k] > 0) drawn_bins.push_back(StillModel{}.bin(sources[k]));
    }
    std::sort(drawn_bins.begin(), drawn_bins.end());
    const auto distinct = std::unique(drawn_bins.begin(), drawn_bins.end()) - drawn_bins.begin();
    EXPECT_EQ(f.occupied_bins(), distinct);
  }
}

TEST(ParticleFilter, SpawnDrawsIsWhatSpawnAtTakes) {
  // The parallel injection places each spawned particle's numbers by this count.
  const PositionVelocityModel model{ParticleFilterConfig{}};
  Rng a(42), b(42);
  (void)model.spawn_at({10.0f, 20.0f}, a);
  b.discard(PositionVelocityModel::spawn_draws);
  EXPECT_EQ(a.next(), b.next());
}

// The default model without spawn_draws: the filter injects serially.
class SerialSpawnModel {
 public:
  using State = PositionVelocity;
  explicit SerialSpawnModel(const ParticleFilterConfig& c) : m_(c) {}
  void predict(State& s, const EgoMotion& ego, Rng& rng) const { m_.predict(s, ego, rng); }
  [[nodiscard]] float likelihood(const State& s, const MotionEvidence& ev) const { return m_.likelihood(s, ev); }
  [[nodiscard]] std::uint64_t bin(const State& s) const { return m_.bin(s); }
  [[nodiscard]] State spawn_at(cv::Point2f p, Rng& rng) const { return m_.spawn_at(p, rng); }

 private:
  PositionVelocityModel m_;
};

TEST(ParticleFilter, ParallelInjectionEqualsTheSerialOne) {
  // Two threads with the default model (parallel injection and evidence grid) against one
  // thread with a model that forces serial injection: the same particles, bit for bit, and
  // the same KLD counts, over frames where the count adapts.
  ParticleFilterConfig cfg;
  cfg.n_min = 500;
  cfg.n_max = 8000;
  cfg.chunk = 64;
  std::vector<std::size_t> sizes[2];
  std::vector<int> bins[2];
  auto steps = [&](auto& f, int k) {
    for (int t = 0; t < 12; ++t) {
      // Spread evidence first (the count rises), then one blob (it falls).
      const cv::Mat d = t < 4 ? blob_image(kSize, {20, 20, 280, 200}, 0.3f) : blob_image(kSize, {60 + 4 * t, 90, 20, 30});
      f.step(translation_ego(0.5, -0.25), make_evidence(d, t + 1));
      sizes[k].push_back(f.size());
      bins[k].push_back(f.occupied_bins());
    }
  };
  std::vector<PositionVelocity> parallel;
  {
    tbb::global_control gc(tbb::global_control::max_allowed_parallelism, 2);
    auto f = make_default_filter(cfg);
    steps(f, 0);
    parallel.assign(f.states().begin(), f.states().end());
  }
  tbb::global_control gc(tbb::global_control::max_allowed_parallelism, 1);
  AdaptiveParticleFilter<SerialSpawnModel> g(SerialSpawnModel(cfg), cfg);
  steps(g, 1);
  EXPECT_EQ(sizes[0], sizes[1]);
  EXPECT_EQ(bins[0], bins[1]);
  EXPECT_NE(sizes[0].front(), sizes[0].back());  // the count did adapt
  ASSERT_EQ(parallel.size(), g.size());
  EXPECT_EQ(0, std::memcmp(parallel.data(), g.states().data(), parallel.size() * sizeof(PositionVelocity)));
}

TEST(ParticleFilter, ZeroEvidenceLeavesNoNaN) {
  ParticleFilterConfig cfg;
  auto f = make_default_filter(cfg);
  const auto zero = make_evidence(cv::Mat(kSize, CV_32F, cv::Scalar(0)));
  for (int t = 0; t < 5; ++t) {
    f.step(identity_ego(), zero);
    double sum = 0.0;
    for (float w : f.weights()) {
      ASSERT_TRUE(std::isfinite(w));
      ASSERT_GE(w, 0.0f);
      sum += w;
    }
    EXPECT_NEAR(sum, 1.0, 1e-4);
    for (const auto& s : f.states()) ASSERT_TRUE(std::isfinite(s.x) && std::isfinite(s.vy));
  }
  // Even a floor of (almost) zero cannot make the weights NaN.
  cfg.likelihood_floor = 1e-300;
  auto g = make_default_filter(cfg);
  for (int t = 0; t < 3; ++t) g.step(identity_ego(), zero);
  for (float w : g.weights()) ASSERT_TRUE(std::isfinite(w));
}

TEST(ParticleFilter, UntrustedEvidenceDoesNotMoveWeights) {
  auto f = make_default_filter(ParticleFilterConfig{});
  const auto blob = make_evidence(blob_image(kSize, {150, 100, 16, 16}));
  for (int t = 0; t < 3; ++t) f.step(identity_ego(), blob);
  const std::vector<float> before(f.weights().begin(), f.weights().end());
  auto other = make_evidence(blob_image(kSize, {20, 20, 40, 40}));
  other.trusted = false;
  EgoMotion failed;  // ok = false
  f.step(failed, other);
  ASSERT_EQ(f.size(), before.size());
  EXPECT_EQ(0, std::memcmp(before.data(), f.weights().data(), before.size() * sizeof(float)));
}

TEST(ParticleFilter, ParticlesOutsideTheFrameGetTheFloor) {
  ParticleFilterConfig cfg;
  const PositionVelocityModel model(cfg);
  const auto ev = make_evidence(cv::Mat(kSize, CV_32F, cv::Scalar(1.0)));
  const double floor_w = std::pow(cfg.likelihood_floor, cfg.likelihood_power);
  EXPECT_NEAR(model.likelihood({-5.0f, 10.0f, 0, 0}, ev), floor_w, 1e-6 * floor_w);  // float weights
  EXPECT_NEAR(model.likelihood({10.0f, 240.0f, 0, 0}, ev), floor_w, 1e-6 * floor_w);
  EXPECT_NEAR(model.likelihood({100.0f, 100.0f, 0, 0}, ev), std::pow(1.0 + cfg.likelihood_floor, cfg.likelihood_power), 1e-6);
  // Eq. 9: the window mean. Half of a 9x9 window on a step edge.
  cv::Mat half(kSize, CV_32F, cv::Scalar(0));
  half.colRange(100, 320).setTo(1.0f);
  const auto ev2 = make_evidence(half);
  const double mean = 5.0 / 9.0;  // columns 96..104, of which 100..104 are 1
  EXPECT_NEAR(model.likelihood({100.0f, 100.0f, 0, 0}, ev2), std::pow(mean + cfg.likelihood_floor, cfg.likelihood_power), 1e-6);
  // The power sharpens it.
  ParticleFilterConfig sharp = cfg;
  sharp.likelihood_power = 2.0;
  const PositionVelocityModel sharp_model(sharp);
  EXPECT_NEAR(sharp_model.likelihood({100.0f, 100.0f, 0, 0}, ev2), std::pow(mean + cfg.likelihood_floor, 2.0), 1e-6);
}

TEST(ParticleFilter, BadConfigNamesTheKey) {
  auto expect_key = [](ParticleFilterConfig c, const std::string& key) {
    try {
      DefaultParticleFilter f(PositionVelocityModel(c), c);
      ADD_FAILURE() << "no error for " << key;
    } catch (const ConfigError& e) {
      EXPECT_NE(std::string(e.what()).find(key), std::string::npos) << e.what();
    }
  };
  ParticleFilterConfig c;
  c.n_min = 6000;
  expect_key(c, "filter.n_min");
  c = {};
  c.window = 0;
  expect_key(c, "filter.window");
  c = {};
  c.position_noise = -1.0;
  expect_key(c, "filter.position_noise");
  c = {};
  c.velocity_noise = -0.5;
  expect_key(c, "filter.velocity_noise");
  c = {};
  c.inject_evidence = 1.5;
  expect_key(c, "filter.inject_evidence");
  c = {};
  c.inject_uniform = -0.1;
  expect_key(c, "filter.inject_uniform");
  c = {};
  c.velocity_damping = 2.0;
  expect_key(c, "filter.velocity_damping");
}

TEST(ParticleFilter, RejectsMalformedEvidence) {
  auto f = make_default_filter(ParticleFilterConfig{});
  MotionEvidence ev;
  ev.frame = 7;
  EXPECT_THROW(f.step(identity_ego(), ev), InputError);
  ev.diff = cv::Mat(kSize, CV_32F, cv::Scalar(0));
  EXPECT_THROW(f.step(identity_ego(), ev), InputError);  // no integral
}

TEST(ParticleFilter, RecoversAfterLosingEverything) {
  auto f = make_default_filter(ParticleFilterConfig{});
  for (int t = 0; t < 6; ++t) f.step(identity_ego(), make_evidence(blob_image(kSize, {20, 20, 16, 16})));
  // The object vanishes and another one appears far away: injection must find it.
  const cv::Rect blob(260, 190, 16, 16);
  for (int t = 0; t < 4; ++t) f.step(identity_ego(), make_evidence(blob_image(kSize, blob)));
  EXPECT_GT(weight_inside(f, cv::Rect2d(blob.x - 4, blob.y - 4, blob.width + 8, blob.height + 8)), 0.7);
}

// ---- On generated sequences (true ego-motion, test-side compensation): the particles must
// settle on the moving objects, not on compensation residue (seed 001's failure).
#include "filter_fixture.hpp"

TEST(ParticleFilterSynthetic, SettlesOnMovingObjects) {
  for (const auto motion : {CameraMotion::Pan, CameraMotion::Shake, CameraMotion::Mixed, CameraMotion::Forward}) {
    SynthConfig sc;
    sc.frames = 40;
    sc.camera = motion;
    sc.seed = 3;
    const auto seq = generate_synthetic(sc);
    const auto run = test::run_synthetic(seq, TrackerConfig{});
    std::printf("%-8s particle precision %.3f  MOTA %.3f IDF1 %.3f  recall %.3f precision %.3f  ids %d\n",
                std::string(to_string(motion)).c_str(), run.particle_precision, run.report.mot.mota,
                run.report.mot.idf1, run.report.detection.recall, run.report.detection.precision,
                run.report.mot.track_ids);
    EXPECT_GT(run.particle_precision, 0.5) << to_string(motion);
  }
}

TEST(ParticleFilter, ModeBalanceKeepsAWeakerObjectPopulated) {
  cv::Mat d(kSize, CV_32F, cv::Scalar(0));
  const cv::Rect strong(60, 60, 20, 20), weak(220, 160, 20, 20);
  d(strong).setTo(1.0f);
  d(weak).setTo(0.3f);
  const auto ev = make_evidence(d);
  auto weak_share = [&](double balance) {
    ParticleFilterConfig cfg;
    cfg.mode_balance = balance;
    auto f = make_default_filter(cfg);
    for (int t = 0; t < 15; ++t) f.step(identity_ego(), ev);
    // Share of the particles (the weights of the last step are before balancing).
    const cv::Rect2d box(weak.x - 4, weak.y - 4, weak.width + 8, weak.height + 8);
    std::size_t inside = 0;
    for (const auto& s : f.states()) inside += box.contains(cv::Point2d(s.x, s.y)) ? 1 : 0;
    return static_cast<double>(inside) / static_cast<double>(f.size());
  };
  // Likelihoods 1 vs 0.09 per frame: plain weights starve the weak object down to what
  // injection gives it (~1 %); sqrt-tempered modes settle near 0.3 sqrt(s) = s, s = 9 %.
  const double plain = weak_share(1.0), balanced = weak_share(0.5);
  std::printf("weak object's particle share: plain %.3f, balanced %.3f\n", plain, balanced);
  EXPECT_GT(balanced, 3.0 * plain);
  EXPECT_GT(balanced, 0.05);
}
