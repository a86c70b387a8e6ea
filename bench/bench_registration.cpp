// Registration benchmarks: every estimator x model at 320x240 and 640x480 on generated
// sequences (accuracy against the exact ego-motion as counters, time per frame pair), the
// correspondence and warping stages alone, and fit_two_pass vs fit_ransac on the SAME
// correspondences.
//
//   build/bin/bench_registration --benchmark_min_time=0.3
//   build/bin/bench_registration --benchmark_filter='Estimate/.*/320x240'
//
// OpenCV runs single-threaded (cv::setNumThreads(1)) unless --threads=N is given, so the
// numbers are per core, like the tracker's frames/s budget. mean_px / median_px: grid error
// (warp.hpp mean_grid_error) of each consecutive pair of a 30-frame generated sequence, a
// refused pair counted with the identity's error; ok: share of pairs the estimator accepted.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cstdlib>
#include <cstring>
#include <map>
#include <numeric>
#include <string>

#include <fmt/format.h>
#include <opencv2/core/utility.hpp>

#include "egotrack/evidence/compensation.hpp"
#include "egotrack/registration/estimator.hpp"
#include "egotrack/registration/features.hpp"
#include "egotrack/registration/ransac.hpp"
#include "egotrack/synthetic/planar_scene.hpp"
#include "egotrack/registration/two_pass.hpp"
#include "egotrack/core/warp.hpp"

using namespace egotrack;

namespace {

constexpr int kFrames = 30;

const SynthSequence& sequence(cv::Size size, CameraMotion motion) {
  static std::map<std::tuple<int, int, CameraMotion>, SynthSequence> cache;
  const auto key = std::tuple{size.width, size.height, motion};
  auto it = cache.find(key);
  if (it != cache.end()) return it->second;
  SynthConfig c;
  c.frames = kFrames;
  c.objects = 3;
  c.camera = motion;
  c.size = size;
  c.seed = 5;
  return cache.emplace(key, generate_synthetic(c)).first->second;
}

void estimate(benchmark::State& state, EstimatorConfig cfg, cv::Size size, CameraMotion motion) {
  const SynthSequence& seq = sequence(size, motion);
  auto est = make_estimator(cfg);
  std::vector<double> err;
  int ok = 0;
  for (std::size_t i = 0; i + 1 < seq.frames.size(); ++i) {
    const EgoMotion e = est->estimate(seq.frames[i], seq.frames[i + 1]);
    ok += e.ok;
    err.push_back(mean_grid_error(e.ok ? e.warp : Warp::identity(), seq.ego_truth[i], size));
  }
  const double mean = std::accumulate(err.begin(), err.end(), 0.0) / static_cast<double>(err.size());
  std::nth_element(err.begin(), err.begin() + static_cast<std::ptrdiff_t>(err.size() / 2), err.end());
  const double median = err[err.size() / 2];
  std::size_t i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(est->estimate(seq.frames[i], seq.frames[i + 1]));
    i = (i + 1) % (seq.frames.size() - 1);
  }
  state.counters["mean_px"] = mean;
  state.counters["median_px"] = median;
  state.counters["ok"] = static_cast<double>(ok) / static_cast<double>(err.size());
}

void correspondences(benchmark::State& state, FeatureConfig fc, cv::Size size) {
  const SynthSequence& seq = sequence(size, CameraMotion::Mixed);
  CorrespondenceFinder finder(fc);
  std::size_t i = 0, n = 0, k = 0;
  for (auto _ : state) {
    n += finder.find(seq.frames[i], seq.frames[i + 1]).size();
    ++k;
    i = (i + 1) % (seq.frames.size() - 1);
  }
  state.counters["matches"] = static_cast<double>(n) / static_cast<double>(std::max<std::size_t>(k, 1));
}

// The fits alone, on the correspondences of every pair of the sequence (found once).
void fit(benchmark::State& state, bool ransac, WarpModelKind model, cv::Size size) {
  const SynthSequence& seq = sequence(size, CameraMotion::Mixed);
  FeatureConfig fc;
  CorrespondenceFinder finder(fc);
  std::vector<Correspondences> all;
  for (std::size_t i = 0; i + 1 < seq.frames.size(); ++i) all.push_back(finder.find(seq.frames[i], seq.frames[i + 1]));
  const TwoPassConfig tp;
  const RansacConfig rc;
  TwoPassScratch ts;
  RansacScratch rs;
  double err = 0;
  for (std::size_t i = 0; i < all.size(); ++i) {
    const EgoMotion e = ransac ? fit_ransac(all[i], model, rc, size, rs) : fit_two_pass(all[i], model, tp, size, ts);
    err += mean_grid_error(e.ok ? e.warp : Warp::identity(), seq.ego_truth[i], size);
  }
  std::size_t i = 0;
  for (auto _ : state) {
    if (ransac) {
      benchmark::DoNotOptimize(fit_ransac(all[i], model, rc, size, rs));
    } else {
      benchmark::DoNotOptimize(fit_two_pass(all[i], model, tp, size, ts));
    }
    i = (i + 1) % all.size();
  }
  state.counters["mean_px"] = err / static_cast<double>(all.size());
}

void warp_image(benchmark::State& state, WarpModelKind model, cv::Size size) {
  const SynthSequence& seq = sequence(size, CameraMotion::Mixed);
  FeatureConfig fc;
  CorrespondenceFinder finder(fc);
  const auto& c = finder.find(seq.frames[0], seq.frames[1]);
  const auto w = fit_warp(model, c.prev, c.cur, {}, size);
  if (!w) {
    state.SkipWithError("no warp");
    return;
  }
  WarpImager imager;
  cv::Mat dst, mask;
  for (auto _ : state) {
    imager.warp(seq.frames[0].gray, *w, dst, &mask);
    benchmark::DoNotOptimize(dst.data);
  }
}

// The compensation stage (blur, warp, mask, difference, optional gradient suppression,
// integral image) on one frame pair with its fitted warp, buffers reused as in a stream.
void compensate_pair(benchmark::State& state, cv::Size size, double gradient_suppression) {
  const SynthSequence& seq = sequence(size, CameraMotion::Mixed);
  EstimatorConfig ec;
  auto estimator = make_estimator(ec);
  const EgoMotion ego = estimator->estimate(seq.frames[0], seq.frames[1]);
  CompensationConfig cc;
  cc.gradient_suppression = gradient_suppression;
  Compensator compensator(cc);
  // Alternate the pair's order so the blurred-frame reuse between calls does not apply
  // (each call blurs both frames, the worst case; in a stream one blur is reused).
  int k = 0;
  for (auto _ : state) {
    const auto& ev = (k++ % 2) ? compensator.compute(seq.frames[0], seq.frames[1], ego)
                               : compensator.compute(seq.frames[2], seq.frames[1], ego);
    benchmark::DoNotOptimize(ev.integral.data);
  }
}

std::string size_name(cv::Size s) { return fmt::format("{}x{}", s.width, s.height); }

}  // namespace

int main(int argc, char** argv) {
  int threads = 1;
  for (int i = 1; i < argc; ++i) {
    if (std::strncmp(argv[i], "--threads=", 10) == 0) threads = std::atoi(argv[i] + 10);
  }
  cv::setNumThreads(threads);
  benchmark::Initialize(&argc, argv);

  const std::array<WarpModelKind, 5> models{WarpModelKind::Similarity, WarpModelKind::Affine, WarpModelKind::Bilinear,
                                            WarpModelKind::PseudoPerspective, WarpModelKind::Homography};
  for (cv::Size size : {cv::Size(320, 240), cv::Size(640, 480)}) {
    for (CameraMotion motion : {CameraMotion::Mixed, CameraMotion::Forward}) {
      auto add = [&](EstimatorKind k, WarpModelKind m, FeatureKind f) {
        EstimatorConfig c;
        c.kind = k;
        c.model = m;
        c.features.kind = f;
        const std::string name = fmt::format("Estimate/{}/{}/{}/{}/{}", to_string(k), to_string(m), to_string(f),
                                             size_name(size), to_string(motion));
        benchmark::RegisterBenchmark(name.c_str(), estimate, c, size, motion)->Unit(benchmark::kMillisecond);
      };
      for (auto m : models) add(EstimatorKind::TwoPass, m, FeatureKind::Klt);
      add(EstimatorKind::TwoPass, WarpModelKind::Affine, FeatureKind::Orb);
      add(EstimatorKind::ThreeBest, WarpModelKind::Affine, FeatureKind::Orb);
      add(EstimatorKind::ThreeBest, WarpModelKind::Affine, FeatureKind::Sift);
      for (auto m : models) add(EstimatorKind::Ransac, m, FeatureKind::Klt);
      add(EstimatorKind::Hybrid, WarpModelKind::Affine, FeatureKind::Klt);
    }
    // Big steps (issue 15): the hybrid's bound is 1.5x two-pass per pair.
    for (EstimatorKind k : {EstimatorKind::TwoPass, EstimatorKind::Hybrid}) {
      EstimatorConfig c;
      c.kind = k;
      benchmark::RegisterBenchmark(
          fmt::format("Estimate/{}/affine/klt/{}/{}", to_string(k), size_name(size), to_string(CameraMotion::Jump)).c_str(),
          estimate, c, size, CameraMotion::Jump)
          ->Unit(benchmark::kMillisecond);
    }
    for (auto f : {FeatureKind::Klt, FeatureKind::Orb, FeatureKind::Sift}) {
      FeatureConfig fc;
      fc.kind = f;
      benchmark::RegisterBenchmark(fmt::format("Correspondences/{}/{}", to_string(f), size_name(size)).c_str(),
                                   correspondences, fc, size)
          ->Unit(benchmark::kMillisecond);
    }
    for (double g0 : {0.0, 20.0}) {
      benchmark::RegisterBenchmark(fmt::format("Compensate/{}/g0:{}", size_name(size), g0).c_str(), compensate_pair,
                                   size, g0)
          ->Unit(benchmark::kMicrosecond);
    }
    for (auto m : models) {
      for (bool r : {false, true}) {
        benchmark::RegisterBenchmark(
            fmt::format("Fit/{}/{}/{}", r ? "ransac" : "two-pass", to_string(m), size_name(size)).c_str(), fit, r, m,
            size)
            ->Unit(benchmark::kMicrosecond);
      }
      benchmark::RegisterBenchmark(fmt::format("WarpImage/{}/{}", to_string(m), size_name(size)).c_str(), warp_image,
                                   m, size)
          ->Unit(benchmark::kMillisecond);
    }
  }
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
