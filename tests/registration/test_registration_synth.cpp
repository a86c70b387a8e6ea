// Registration accuracy of the estimators on generated sequences with exact ego-motion
// (synth.hpp): 320x240, 60 frames, 3 moving objects.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <map>
#include <numeric>
#include <tuple>

#include <fmt/format.h>

#include "egotrack/registration/estimator.hpp"
#include "egotrack/registration/features.hpp"
#include "egotrack/registration/two_pass.hpp"
#include "egotrack/synthetic/planar_scene.hpp"
#include "egotrack/core/warp.hpp"
#include "test_support.hpp"

using namespace egotrack;

namespace {

struct Accuracy {
  double mean = 0, median = 0, worst = 0;
  int ok = 0, pairs = 0;
};

// Grid error of every consecutive pair; a pair the estimator refuses counts with the error
// of the identity (what the pipeline would then assume), so refusing cannot look accurate.
Accuracy run(EgoMotionEstimator& est, const SynthSequence& seq) {
  std::vector<double> err;
  Accuracy a;
  for (std::size_t i = 0; i + 1 < seq.frames.size(); ++i) {
    const EgoMotion e = est.estimate(seq.frames[i], seq.frames[i + 1]);
    a.ok += e.ok ? 1 : 0;
    err.push_back(mean_grid_error(e.ok ? e.warp : Warp::identity(), seq.ego_truth[i], seq.frames[i].size()));
  }
  a.pairs = static_cast<int>(err.size());
  a.mean = std::accumulate(err.begin(), err.end(), 0.0) / err.size();
  a.worst = *std::max_element(err.begin(), err.end());
  std::nth_element(err.begin(), err.begin() + err.size() / 2, err.end());
  a.median = err[err.size() / 2];
  return a;
}

// Generated once per (motion, seed) and shared by the tests of this file.
const SynthSequence& sequence(CameraMotion m, unsigned seed = 1) {
  static std::map<std::pair<CameraMotion, unsigned>, SynthSequence> cache;
  auto it = cache.find({m, seed});
  if (it != cache.end()) return it->second;
  SynthConfig c;
  c.frames = 60;
  c.objects = 3;
  c.camera = m;
  c.size = {320, 240};
  c.seed = seed;
  return cache.emplace(std::pair{m, seed}, generate_synthetic(c)).first->second;
}

EstimatorConfig config(EstimatorKind k, WarpModelKind m) {
  EstimatorConfig c;
  c.kind = k;
  c.model = m;
  return c;
}

const std::array<CameraMotion, 5> kSimilarityMotions{CameraMotion::Pan, CameraMotion::Zoom, CameraMotion::Rotate,
                                                     CameraMotion::Shake, CameraMotion::Mixed};

}  // namespace

TEST(RegistrationSynth, TwoPassAffineMeanErrorAtMostATenthOfAPixel) {
  for (auto m : kSimilarityMotions) {
    const SynthSequence& seq = sequence(m);
    auto est = make_estimator(config(EstimatorKind::TwoPass, WarpModelKind::Affine));
    const Accuracy a = run(*est, seq);
    std::printf("two-pass affine  %-7s mean %.3f median %.3f worst %.3f px, ok %d/%d\n",
                std::string(to_string(m)).c_str(), a.mean, a.median, a.worst, a.ok, a.pairs);
    EXPECT_EQ(a.ok, a.pairs) << to_string(m);
    EXPECT_LE(a.mean, 0.1) << to_string(m);
  }
}

TEST(RegistrationSynth, ThreeBestMedianErrorAtMostOnePixel) {
  for (auto m : kSimilarityMotions) {
    const SynthSequence& seq = sequence(m);
    auto est = make_estimator(config(EstimatorKind::ThreeBest, WarpModelKind::Affine));
    const Accuracy a = run(*est, seq);
    std::printf("three-best       %-7s mean %.3f median %.3f worst %.3f px, ok %d/%d\n",
                std::string(to_string(m)).c_str(), a.mean, a.median, a.worst, a.ok, a.pairs);
    EXPECT_LE(a.median, 1.0) << to_string(m);
  }
}

TEST(RegistrationSynth, PseudoPerspectiveAtLeastHalvesTheAffineErrorOnForwardMotion) {
  const SynthSequence& seq = sequence(CameraMotion::Forward);
  auto affine = make_estimator(config(EstimatorKind::TwoPass, WarpModelKind::Affine));
  auto pseudo = make_estimator(config(EstimatorKind::TwoPass, WarpModelKind::PseudoPerspective));
  const Accuracy a = run(*affine, seq);
  const Accuracy p = run(*pseudo, seq);
  std::printf("forward: affine mean %.3f median %.3f, pseudo-perspective mean %.3f median %.3f px\n", a.mean,
              a.median, p.mean, p.median);
  EXPECT_EQ(p.ok, p.pairs);
  EXPECT_LE(p.mean, 0.5 * a.mean);
}

TEST(RegistrationSynth, RansacBaselineIsAccurateToo) {
  // The baseline the others are compared with must itself be sound on these sequences.
  const SynthSequence& seq = sequence(CameraMotion::Mixed, 2);
  auto est = make_estimator(config(EstimatorKind::Ransac, WarpModelKind::Affine));
  const Accuracy a = run(*est, seq);
  std::printf("ransac affine    mixed   mean %.3f median %.3f worst %.3f px, ok %d/%d\n", a.mean, a.median, a.worst,
              a.ok, a.pairs);
  EXPECT_EQ(a.ok, a.pairs);
  EXPECT_LE(a.mean, 0.1);
}

// The sweep behind TwoPassConfig's defaults (docs/registration.md). Not a check: run with
//   build/bin/test_registration_synth --gtest_also_run_disabled_tests --gtest_filter='*Sweep*'
TEST(RegistrationSynth, DISABLED_EpsilonSweep) {
  struct Case {
    const char* name;
    SynthConfig cfg;
    WarpModelKind model;
  };
  std::vector<Case> cases;
  for (auto m : {CameraMotion::Pan, CameraMotion::Zoom, CameraMotion::Rotate, CameraMotion::Shake, CameraMotion::Mixed,
                 CameraMotion::Forward}) {
    for (int hard = 0; hard < 2; ++hard) {
      SynthConfig c;
      c.camera = m;
      c.frames = 40;
      c.seed = 3 + hard;
      if (hard) c.objects = 6, c.object_size_max = 0.3, c.object_speed_min = 0.5;
      cases.push_back({hard ? "hard" : "default", c,
                       m == CameraMotion::Forward ? WarpModelKind::PseudoPerspective : WarpModelKind::Affine});
    }
  }
  // Correspondences once per pair; the sweep re-fits only.
  struct Pair {
    Correspondences c;
    Warp truth;
    WarpModelKind model;
    bool hard;
  };
  std::vector<Pair> pairs;
  for (const auto& k : cases) {
    const SynthSequence seq = generate_synthetic(k.cfg);
    CorrespondenceFinder f(FeatureConfig{});
    for (std::size_t i = 0; i + 1 < seq.frames.size(); ++i) {
      pairs.push_back({f.find(seq.frames[i], seq.frames[i + 1]), seq.ego_truth[i], k.model, k.cfg.objects > 3});
    }
  }
  auto score = [&](const TwoPassConfig& tp) {
    std::array<std::vector<double>, 2> err;
    for (const auto& p : pairs) {
      const EgoMotion e = fit_two_pass(p.c, p.model, tp, {320, 240});
      err[p.hard].push_back(mean_grid_error(e.ok ? e.warp : Warp::identity(), p.truth, {320, 240}));
    }
    std::string out;
    for (auto& v : err) {
      const double mean = std::accumulate(v.begin(), v.end(), 0.0) / v.size();
      std::sort(v.begin(), v.end());
      out += fmt::format(" | {:6.3f} {:6.3f} {:6.3f}", mean, v[v.size() / 2], v.back());
    }
    return out;
  };
  std::printf("%zu pairs; columns: mean median worst px (default objects | 6 larger, slower objects)\n", pairs.size());
  // trim share 1.0 = no concentration passes (plain Jung-Sukhatme thresholding).
  for (double trim : {1.0, 0.5, 0.3}) {
    const int tpasses = trim < 1.0 ? 3 : 0;
    for (double cap : {1.0, 2.0, 4.0}) {
      for (double k : {1.0, 3.0, 5.0}) {
        for (double lo : {0.25, 0.5, 1.0}) {
          TwoPassConfig tp;
          tp.trim = trim, tp.trim_passes = tpasses, tp.epsilon = cap, tp.mad_factor = k, tp.epsilon_min = lo;
          std::printf("trim %.1f robust cap %.1f k %.0f min %.2f%s\n", trim, cap, k, lo, score(tp).c_str());
        }
      }
    }
    for (double eps : {0.5, 1.0, 2.0, 4.0}) {
      TwoPassConfig tp;
      tp.trim = trim, tp.trim_passes = tpasses, tp.robust_epsilon = false, tp.epsilon = eps;
      tp.epsilon_min = std::min(eps, 0.5);
      std::printf("trim %.1f fixed  eps %.1f               %s\n", trim, eps, score(tp).c_str());
    }
    TwoPassConfig tp;
    tp.trim = trim, tp.trim_passes = tpasses, tp.max_passes = 2;
    std::printf("trim %.1f default but max_passes 2     %s\n", trim, score(tp).c_str());
  }
}

TEST(RegistrationSynth, WeakBackgroundTwoPassNoWorseThanRansac) {
  // Textured movers over a weakly textured background (docs/registration/weak_background.sh):
  // the background keeps 20 % of its contrast, three strongly textured objects up to 35 % of
  // the frame width hold many of the corners. Pooled over seeds 1-6, 29 pairs each. Measured:
  // two-pass 0.015 px mean, worst pair 0.03 (started from T0 on all: 0.053, worst 1.77 px),
  // RANSAC 0.020, worst 0.24.
  std::vector<SynthSequence> seqs;
  for (unsigned seed = 1; seed <= 6; ++seed) {
    SynthConfig c;
    c.frames = 30;
    c.camera = CameraMotion::Mixed;
    c.seed = seed;
    c.background_contrast = 0.2;
    c.object_size_max = 0.35;
    c.object_contrast = 1.0;
    seqs.push_back(generate_synthetic(c));
  }
  auto pooled = [&](EstimatorConfig ec) {
    Accuracy all;
    for (const auto& seq : seqs) {
      auto est = make_estimator(ec);
      const Accuracy a = run(*est, seq);
      all.mean += a.mean * a.pairs;
      all.pairs += a.pairs;
      all.ok += a.ok;
      all.worst = std::max(all.worst, a.worst);
    }
    all.mean /= all.pairs;
    return all;
  };
  const Accuracy two_pass = pooled(config(EstimatorKind::TwoPass, WarpModelKind::Affine));
  const Accuracy ransac = pooled(config(EstimatorKind::Ransac, WarpModelKind::Affine));
  EstimatorConfig plain = config(EstimatorKind::TwoPass, WarpModelKind::Affine);
  plain.two_pass.consensus_threshold = 0;
  const Accuracy from_all = pooled(plain);
  std::printf("weak background: two-pass mean %.3f worst %.3f, from T0 on all %.3f worst %.3f, ransac %.3f worst %.3f px\n",
              two_pass.mean, two_pass.worst, from_all.mean, from_all.worst, ransac.mean, ransac.worst);
  EXPECT_EQ(two_pass.ok, two_pass.pairs);
  EXPECT_LE(two_pass.mean, ransac.mean);
  EXPECT_LT(two_pass.worst, 0.5);
  EXPECT_GT(from_all.worst, 1.0);  // the case the consensus start is for
}

// Big steps over a photo (docs/registration/big_steps.sh's photo-320x240 sequences of seeds 2
// and 4, the photo of MOT17-04 and -10): each pair jumps 20-40 px and turns up to 10 degrees.
// Of two-pass's two runs (from RANSAC's consensus and from all correspondences) the one from all
// bent the homography's perspective row onto more correspondences, which gave it more support
// at the common threshold t while it was 1.04-1.18 px off at the corners: written ok=1 by the
// count alone (ego.two_pass.cost_gate 1000). On seed 4 the two runs differ by 1.09 px mean grid
// distance (> t = 0.97 px), so the default judges them by the MSAC cost and keeps the
// consensus run (< 1 px); on seed 2 they differ by 0.32 px (< t = 1.47 px: both runs are bent)
// and the count's choice stays, 1.18 px off: the default leaves that pair; always by cost
// (cost_gate 0) gets it under 1 px (0.91), at the price of moving ordinary footage
// (docs/registration.md, session 9).
TEST(RegistrationSynth, BigStepsOverAPhotoWrittenOkAreRightWhereTheRunsDisagreeBeyondTheNoise) {
  const auto data = test::shared_data_dir();
  if (data.empty() || !std::filesystem::is_directory(data / "mot17-mini")) GTEST_SKIP() << "no shared data";
  for (const auto& [seed, clip, false_ok_default] :
       {std::tuple{2U, "MOT17-04-FRCNN", 1}, std::tuple{4U, "MOT17-10-FRCNN", 0}}) {
    SynthConfig c;
    c.frames = 20;
    c.objects = 3;
    c.camera = CameraMotion::Jump;
    c.size = {320, 240};
    c.seed = seed;
    c.background = data / "mot17-mini" / clip / "img1" / "000001.jpg";
    const SynthSequence seq = generate_synthetic(c);
    auto false_ok = [&](double gate) {
      EstimatorConfig ec;
      if (gate >= 0) ec.two_pass.cost_gate = gate;
      auto est = make_estimator(ec);
      int k = 0;
      for (std::size_t i = 0; i + 1 < seq.frames.size(); ++i) {
        const EgoMotion e = est->estimate(seq.frames[i], seq.frames[i + 1]);
        k += e.ok && mean_grid_error(e.warp, seq.ego_truth[i], seq.frames[i].size()) > 1.0 ? 1 : 0;
      }
      return k;
    };
    EXPECT_EQ(false_ok(1000), 1) << "seed " << seed << ": the case this is for";
    EXPECT_EQ(false_ok(-1), false_ok_default) << "seed " << seed << ": the default";
    EXPECT_EQ(false_ok(0), 0) << "seed " << seed << ": always by cost";
  }
}
