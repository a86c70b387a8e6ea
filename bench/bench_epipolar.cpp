// Cost of the epipolar estimator per frame pair on a rendered 3-D scene (forward path, 20%
// coverage, IMU prior), SIFT and ORB descriptors, at 320x240 and 640x480; the split alone on
// the same matches; and a RANSAC homography on them for scale. Each iteration estimates a new
// pair (the previous frame's features are remembered, as in a running sequence).
#include <benchmark/benchmark.h>

#include <opencv2/calib3d.hpp>

#include "egotrack/registration/epipolar.hpp"
#include "egotrack/synthetic/scene3d.hpp"
#include "egotrack/registration/imu_prior.hpp"

namespace {

using namespace egotrack;

const Scene3dSequence& scene(int width) {
  static Scene3dSequence small, large;
  Scene3dSequence& s = width <= 320 ? small : large;
  if (s.frames.empty()) {
    Scene3dConfig c;
    c.frames = 12;
    c.size = width <= 320 ? cv::Size(320, 240) : cv::Size(640, 480);
    c.seed = 7;
    s = generate_scene3d(c);
  }
  return s;
}

void BM_EpipolarEstimate(benchmark::State& state) {
  const auto& s = scene(static_cast<int>(state.range(0)));
  EstimatorConfig c;
  c.kind = EstimatorKind::Epipolar;
  c.model = WarpModelKind::Homography;
  c.epipolar.descriptor = state.range(1) ? FeatureKind::Orb : FeatureKind::Sift;
  EpipolarEstimator est(c, s.K, s.imu);
  std::size_t k = 1;
  for (auto _ : state) {
    benchmark::DoNotOptimize(est.estimate(s.frames[k - 1], s.frames[k]));
    k = k + 1 < s.frames.size() ? k + 1 : 1;
  }
  state.SetLabel(state.range(1) ? "orb" : "sift");
}
BENCHMARK(BM_EpipolarEstimate)->Args({320, 0})->Args({640, 0})->Args({320, 1})->Args({640, 1})
    ->Unit(benchmark::kMillisecond);

void BM_SplitOnly(benchmark::State& state) {
  const auto& s = scene(640);
  EstimatorConfig c;
  c.kind = EstimatorKind::Epipolar;
  EpipolarEstimator est(c, s.K, s.imu);
  (void)est.estimate(s.frames[2], s.frames[3]);
  const auto m = est.last_matches();
  const auto motion = imu_motion(s.imu, 3, 4);
  const cv::Matx33d F = fundamental_from_motion(s.K, *motion);
  for (auto _ : state) benchmark::DoNotOptimize(split_by_epipolar(m.prev, m.cur, F, c.epipolar));
  state.SetLabel(std::to_string(m.prev.size()) + " matches");
}
BENCHMARK(BM_SplitOnly)->Unit(benchmark::kMillisecond);

void BM_RansacHomographySameMatches(benchmark::State& state) {
  const auto& s = scene(640);
  EstimatorConfig c;
  c.kind = EstimatorKind::Epipolar;
  EpipolarEstimator est(c, s.K, s.imu);
  (void)est.estimate(s.frames[2], s.frames[3]);
  const auto m = est.last_matches();
  for (auto _ : state) benchmark::DoNotOptimize(cv::findHomography(m.prev, m.cur, cv::RANSAC, 1.0));
}
BENCHMARK(BM_RansacHomographySameMatches)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
