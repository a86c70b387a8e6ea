// Fourier-Mellin estimator and its phase correlation, ms per frame pair at 320x240 and 640x480,
// against cv::phaseCorrelate; and Thoduka et al.'s threshold detector (their pipeline after the
// compensated difference) per frame. Run: build/bin/bench_fourier_mellin
#include <benchmark/benchmark.h>

#include <opencv2/imgproc.hpp>

#include "egotrack/evidence/compensation.hpp"
#include "egotrack/evidence/threshold_detector.hpp"
#include "egotrack/registration/fourier_mellin.hpp"
#include "egotrack/synthetic/planar_scene.hpp"

namespace {

// Textured frames related by a known similarity (rotation 3 deg, scale 1.02, shift 9, -6).
std::pair<egotrack::Frame, egotrack::Frame> make_pair(cv::Size size) {
  cv::RNG rng(5);
  cv::Mat noise(size.height + 200, size.width + 200, CV_32F), acc = cv::Mat::zeros(noise.size(), CV_32F), b;
  for (double sigma : {1.0, 4.0, 12.0}) {
    rng.fill(noise, cv::RNG::NORMAL, 0.0, 1.0);
    cv::GaussianBlur(noise, b, cv::Size(0, 0), sigma);
    cv::normalize(b, b, -1, 1, cv::NORM_MINMAX);
    acc += b;
  }
  cv::Mat tex;
  cv::normalize(acc, acc, 20, 230, cv::NORM_MINMAX);
  acc.convertTo(tex, CV_8U);
  egotrack::Frame prev, cur;
  prev.gray = tex(cv::Rect(100, 100, size.width, size.height)).clone();
  const cv::Point2f c(100 + size.width / 2.0f, 100 + size.height / 2.0f);
  cv::Mat M = cv::getRotationMatrix2D(c, 3.0, 1.02);
  M.at<double>(0, 2) += 9 - 100;
  M.at<double>(1, 2) += -6 - 100;
  cv::warpAffine(tex, cur.gray, M, size);
  prev.index = 1;
  cur.index = 2;
  return {prev, cur};
}

void BM_FourierMellin(benchmark::State& state) {
  const cv::Size size(static_cast<int>(state.range(0)), static_cast<int>(state.range(1)));
  auto [prev, cur] = make_pair(size);
  egotrack::FourierMellinConfig cfg;
  cfg.refine_passes = static_cast<int>(state.range(2));
  cfg.candidates = static_cast<int>(state.range(3));
  cfg.max_work_width = static_cast<int>(state.range(4));
  egotrack::FourierMellinEstimator fm(cfg);
  (void)fm.estimate(prev, cur);  // allocation happens on the first pair
  for (auto _ : state) benchmark::DoNotOptimize(fm.estimate(prev, cur));
  state.counters["fps"] = benchmark::Counter(1.0, benchmark::Counter::kIsIterationInvariantRate);
}
// width, height, refine passes, candidates, max work width
BENCHMARK(BM_FourierMellin)->ArgNames({"w", "h", "refine", "cand", "maxw"})
    ->Args({320, 240, 1, 2, 320})->Args({320, 240, 0, 1, 320})->Args({640, 480, 1, 2, 320})
    ->Args({640, 480, 1, 2, 640})->Unit(benchmark::kMillisecond);

void BM_PhaseCorrelator(benchmark::State& state) {
  const cv::Size size(static_cast<int>(state.range(0)), static_cast<int>(state.range(1)));
  auto [prev, cur] = make_pair(size);
  cv::Mat a, b;
  prev.gray.convertTo(a, CV_32F);
  cur.gray.convertTo(b, CV_32F);
  egotrack::PhaseCorrelator pc(size);
  for (auto _ : state) benchmark::DoNotOptimize(pc.correlate_images(a, b));
}
BENCHMARK(BM_PhaseCorrelator)->Args({320, 240})->Args({64, 64})->Unit(benchmark::kMillisecond);

void BM_CvPhaseCorrelate(benchmark::State& state) {
  const cv::Size size(static_cast<int>(state.range(0)), static_cast<int>(state.range(1)));
  auto [prev, cur] = make_pair(size);
  cv::Mat a, b, window;
  prev.gray.convertTo(a, CV_32F);
  cur.gray.convertTo(b, CV_32F);
  cv::createHanningWindow(window, size, CV_32F);
  for (auto _ : state) benchmark::DoNotOptimize(cv::phaseCorrelate(a, b, window));
}
BENCHMARK(BM_CvPhaseCorrelate)->Args({320, 240})->Unit(benchmark::kMillisecond);

// The detector on a generator frame (mixed camera, 3 objects) after Fourier-Mellin and
// compensation; only detect() is timed.
void BM_ThresholdDetector(benchmark::State& state) {
  egotrack::SynthConfig sc;
  sc.frames = 6;
  sc.size = {static_cast<int>(state.range(0)), static_cast<int>(state.range(1))};
  const auto seq = egotrack::generate_synthetic(sc);
  egotrack::FourierMellinEstimator fm{egotrack::FourierMellinConfig{}};
  const auto ego = fm.estimate(seq.frames[4], seq.frames[5]);
  const auto evidence = egotrack::compensate(seq.frames[4], seq.frames[5], ego);
  egotrack::DetectionConfig dc;
  dc.edge_source = static_cast<egotrack::EdgeMaskSource>(state.range(2));
  egotrack::ThresholdDetector det(dc);
  (void)det.detect(evidence, seq.frames[5]);
  for (auto _ : state) benchmark::DoNotOptimize(det.detect(evidence, seq.frames[5]));
}
// width, height, edge source (0 frame, 1 threshold)
BENCHMARK(BM_ThresholdDetector)->ArgNames({"w", "h", "edges"})->Args({320, 240, 0})->Args({320, 240, 1})
    ->Args({640, 480, 0})->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
