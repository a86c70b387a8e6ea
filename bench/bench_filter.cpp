// Benchmarks of the particle filter, the clusterer and the track manager.
//   build/bin/bench_filter --benchmark_min_time=0.2
// Step/<particles>/<height>/<threads>: one step() with the count pinned (n_min = n_max) on a
// difference image with three blobs and 3 % scattered residue; threads via tbb::global_control.

#include <benchmark/benchmark.h>

#include <opencv2/imgproc.hpp>
#include <tbb/global_control.h>

#include "egotrack/tracking/clustering.hpp"
#include "egotrack/tracking/particle_model.hpp"
#include "egotrack/tracking/track_manager.hpp"

using namespace egotrack;

namespace {

MotionEvidence make_evidence(cv::Size size, unsigned seed = 1) {
  MotionEvidence ev;
  ev.frame = 1;
  ev.trusted = true;
  cv::Mat d(size, CV_32F);
  cv::RNG rng(seed);
  rng.fill(d, cv::RNG::UNIFORM, 0.0, 1.0);
  cv::threshold(d, d, 0.97, 0.0, cv::THRESH_TOZERO);
  d *= 0.3;
  const double s = size.width / 320.0;
  for (const auto& r : {cv::Rect2d(40, 60, 16, 32), cv::Rect2d(150, 100, 24, 40), cv::Rect2d(250, 150, 20, 20)}) {
    d(cv::Rect(cv::Rect2d(r.x * s, r.y * s, r.width * s, r.height * s))).setTo(0.8f);
  }
  ev.diff = d;
  ev.valid = cv::Mat(size, CV_8U, cv::Scalar(255));
  cv::integral(d, ev.integral, CV_64F);
  return ev;
}

EgoMotion small_pan() {
  EgoMotion e;
  e.ok = true;
  e.warp.params = {1, 0, 0.5, 0, 1, -0.25, 0, 0, 0, 0};
  e.warp.H_cur_prev = cv::Matx33d(1, 0, 0.5, 0, 1, -0.25, 0, 0, 1);
  return e;
}

void Step(benchmark::State& state) {
  const auto n = static_cast<int>(state.range(0));
  const cv::Size size = state.range(1) == 240 ? cv::Size(320, 240) : cv::Size(640, 480);
  tbb::global_control gc(tbb::global_control::max_allowed_parallelism, static_cast<std::size_t>(state.range(2)));
  ParticleFilterConfig cfg;
  cfg.n_min = cfg.n_max = n;
  auto f = make_default_filter(cfg);
  const auto ev = make_evidence(size);
  const auto ego = small_pan();
  for (int i = 0; i < 5; ++i) f.step(ego, ev);  // steady state
  for (auto _ : state) {
    f.step(ego, ev);
    benchmark::DoNotOptimize(f.weights().data());
  }
  state.counters["particles"] = static_cast<double>(f.size());
  state.SetItemsProcessed(state.iterations() * n);
}
BENCHMARK(Step)
    ->ArgNames({"n", "h", "threads"})
    ->ArgsProduct({{1000, 5000, 20000}, {240, 480}, {1, 2}})
    ->Unit(benchmark::kMicrosecond);

// The default configuration (adaptive count) on the same evidence, single thread.
void StepDefault(benchmark::State& state) {
  tbb::global_control gc(tbb::global_control::max_allowed_parallelism, 1);
  auto f = make_default_filter(ParticleFilterConfig{});
  const auto ev = make_evidence({320, 240});
  const auto ego = small_pan();
  for (int i = 0; i < 10; ++i) f.step(ego, ev);
  for (auto _ : state) f.step(ego, ev);
  state.counters["particles"] = static_cast<double>(f.size());
  state.counters["bins"] = f.occupied_bins();
}
BENCHMARK(StepDefault)->Unit(benchmark::kMicrosecond);

void Cluster(benchmark::State& state) {
  const cv::Size size = state.range(0) == 240 ? cv::Size(320, 240) : cv::Size(640, 480);
  tbb::global_control gc(tbb::global_control::max_allowed_parallelism, 1);
  auto f = make_default_filter(ParticleFilterConfig{});
  const auto ev = make_evidence(size);
  for (int i = 0; i < 10; ++i) f.step(small_pan(), ev);
  std::vector<Particle> ps;
  to_particles(f, ps);
  ParticleClusterer clusterer{ClusterConfig{}};
  std::vector<egotrack::Cluster> out;
  for (auto _ : state) {
    clusterer.cluster(ps, ev, out);
    benchmark::DoNotOptimize(out.data());
  }
  state.counters["particles"] = static_cast<double>(ps.size());
  state.counters["clusters"] = static_cast<double>(out.size());
}
BENCHMARK(Cluster)->Arg(240)->Arg(480)->Unit(benchmark::kMicrosecond);

void TrackUpdate(benchmark::State& state) {
  const auto n = static_cast<int>(state.range(0));
  TrackManager tm{TrackManagerConfig{}};
  std::vector<egotrack::Cluster> cs(static_cast<std::size_t>(n));
  int frame = 0;
  const auto ego = small_pan();
  for (auto _ : state) {
    ++frame;
    for (int i = 0; i < n; ++i) {
      auto& c = cs[static_cast<std::size_t>(i)];
      const double x = 20 + 30.0 * (i % 10) + 0.5 * (frame % 50), y = 20 + 40.0 * (i / 10);
      c.box = cv::Rect2d(x, y, 12, 24);
      c.mean = {x + 6, y + 12};
      c.mass = 0.05;
    }
    benchmark::DoNotOptimize(tm.update(cs, ego, frame).data());
  }
}
BENCHMARK(TrackUpdate)->Arg(5)->Arg(30)->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
