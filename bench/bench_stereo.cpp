// The stages of Min & Huang's stereo residual flow per frame, at 320x240 and 640x480 on a
// rendered forward scene: SGBM disparity (3-way and full), mixed flow (DIS presets, Farneback),
// the odometry, the residual evidence, and the whole StereoPipeline in both orders (compensated /
// Min & Huang's).
//   build/bin/bench_stereo --benchmark_min_time=0.5
#include <benchmark/benchmark.h>

#include <map>

#include "egotrack/stereo/residual_flow.hpp"
#include "egotrack/synthetic/scene3d.hpp"
#include "egotrack/stereo/disparity.hpp"
#include "egotrack/stereo/odometry.hpp"
#include "egotrack/stereo/pipeline.hpp"

using namespace egotrack;

namespace {

const Scene3dSequence& scene(int width) {
  static std::map<int, Scene3dSequence> cache;
  auto it = cache.find(width);
  if (it == cache.end()) {
    Scene3dConfig c;
    c.frames = 4;
    c.size = cv::Size(width, width * 3 / 4);
    c.stereo = true;
    c.stereo_baseline = 0.3;
    c.seed = 3;
    it = cache.emplace(width, generate_scene3d(c)).first;
  }
  return it->second;
}


void rate(benchmark::State& s) {
  s.counters["frames/s"] = benchmark::Counter(static_cast<double>(s.iterations()), benchmark::Counter::kIsRate);
}

// args: width, 3-way (1) or full SGBM (0)
void BM_Disparity(benchmark::State& s) {
  const auto& seq = scene(static_cast<int>(s.range(0)));
  StereoConfig c;
  c.three_way = s.range(1) != 0;
  DisparityEstimator sgbm(c);
  for (auto _ : s) benchmark::DoNotOptimize(sgbm.compute(seq.frames[1].gray, seq.right[1].gray).data);
  rate(s);
}
BENCHMARK(BM_Disparity)->Args({320, 1})->Args({320, 0})->Args({640, 1})->Args({640, 0})->Unit(benchmark::kMillisecond);

// args: width, FlowMethod
void BM_MixedFlow(benchmark::State& s) {
  const auto& seq = scene(static_cast<int>(s.range(0)));
  StereoConfig c;
  c.flow = static_cast<FlowMethod>(s.range(1));
  MixedFlow flow(c);
  for (auto _ : s) benchmark::DoNotOptimize(flow.compute(seq.frames[2].gray, seq.frames[1].gray).data);
  s.SetLabel(std::string(to_string(c.flow)));
  rate(s);
}
BENCHMARK(BM_MixedFlow)
    ->ArgsProduct({{320, 640},
                   {static_cast<int>(FlowMethod::DisUltrafast), static_cast<int>(FlowMethod::DisFast),
                    static_cast<int>(FlowMethod::DisMedium), static_cast<int>(FlowMethod::Farneback)}})
    ->Unit(benchmark::kMillisecond);

// args: width; the odometry on Lucas-Kanade tracks (the default, compensated order).
void BM_Odometry(benchmark::State& s) {
  const auto& seq = scene(static_cast<int>(s.range(0)));
  const StereoCalib calib = stereo_calib(seq);
  DisparityEstimator sgbm;
  const cv::Mat disparity = sgbm.compute(seq.frames[2].gray, seq.right[2].gray).clone();
  StereoOdometry vo(StereoConfig{}, calib);
  for (auto _ : s) benchmark::DoNotOptimize(vo.estimate_tracked(seq.frames[2].gray, disparity, seq.frames[1].gray).V);
  rate(s);
}
BENCHMARK(BM_Odometry)->Arg(320)->Arg(640)->Unit(benchmark::kMillisecond);

// args: width; texture mask + ego-warp of the previous frame + evidence (without the flow).
void BM_ResidualEvidence(benchmark::State& s) {
  const auto& seq = scene(static_cast<int>(s.range(0)));
  const StereoCalib calib = stereo_calib(seq);
  DisparityEstimator sgbm;
  const cv::Mat disparity = sgbm.compute(seq.frames[2].gray, seq.right[2].gray).clone();
  StereoOdometry vo(StereoConfig{}, calib);
  const StereoMotion motion = vo.estimate_tracked(seq.frames[2].gray, disparity, seq.frames[1].gray);
  ResidualFlow residual(StereoConfig{}, calib);
  const cv::Mat zero(disparity.size(), CV_32FC2, cv::Scalar::all(0));
  for (auto _ : s) {
    residual.set_texture(seq.frames[2].gray);
    benchmark::DoNotOptimize(residual.warp_previous(motion, disparity, seq.frames[1].gray).data);
    benchmark::DoNotOptimize(residual.compute_compensated(3, motion, zero).diff.data);
  }
  rate(s);
}
BENCHMARK(BM_ResidualEvidence)->Arg(320)->Arg(640)->Unit(benchmark::kMillisecond);

// args: width, compensated order (1) or Min & Huang's (0); one frame of the whole pipeline.
void BM_StereoPipeline(benchmark::State& s) {
  const auto& seq = scene(static_cast<int>(s.range(0)));
  StereoConfig c;
  c.compensated_flow = s.range(1) != 0;
  StereoPipeline pipeline(c, stereo_calib(seq));
  (void)pipeline.process(seq.frames[0], seq.right[0]);  // the first frame has no flow: not timed
  std::size_t i = 1;
  for (auto _ : s) {
    // Cycles through the frames; the step from the last back to the first is a larger motion.
    benchmark::DoNotOptimize(pipeline.process(seq.frames[i], seq.right[i]).boxes.size());
    i = (i + 1) % seq.frames.size();
  }
  rate(s);
}
BENCHMARK(BM_StereoPipeline)->Args({320, 1})->Args({320, 0})->Args({640, 1})->Args({640, 0})->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
