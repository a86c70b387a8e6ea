// The whole default Tracker (two-pass affine + adaptive particle filter + clusters + tracks,
// no rendering) on generated frames (mixed camera, 3 objects), per frame.
//
//   build/bin/bench_pipeline --benchmark_min_time=2
//   build/bin/bench_pipeline --benchmark_filter='Pipeline/320x240/threads:1'
//
// Pipeline/<size>/threads:<n>: TrackerConfig::threads = n (a tbb::global_control, which also
// bounds OpenCV: it runs on TBB here). The frames play forwards and backwards (ping-pong), so
// the tracker stays in its steady state without a reset. Counters: frames/s (items), the mean
// per-stage milliseconds the Tracker reports, and the mean particle count. `egotrack bench`
// measures the same pipeline from the command line (docs/benchmarks.md).
#include <benchmark/benchmark.h>

#include <map>
#include <utility>

#include <fmt/format.h>

#include "egotrack/synthetic/planar_scene.hpp"
#include "egotrack/tracker.hpp"

using namespace egotrack;

namespace {

const SynthSequence& sequence(cv::Size size) {
  static std::map<std::pair<int, int>, SynthSequence> cache;
  const auto key = std::pair{size.width, size.height};
  auto it = cache.find(key);
  if (it != cache.end()) return it->second;
  SynthConfig c;
  c.frames = 40;
  c.objects = 3;
  c.camera = CameraMotion::Mixed;
  c.size = size;
  c.seed = 1;
  return cache.emplace(key, generate_synthetic(c)).first->second;
}

void pipeline(benchmark::State& state, cv::Size size, int threads) {
  const SynthSequence& seq = sequence(size);
  TrackerConfig config;
  config.threads = threads;
  Tracker tracker(config);
  const auto n = static_cast<int>(seq.frames.size());
  int i = 0, dir = 1;
  auto next = [&]() -> const Frame& {
    const Frame& f = seq.frames[static_cast<std::size_t>(i)];
    if (i + dir < 0 || i + dir >= n) dir = -dir;
    i += dir;
    return f;
  };
  for (int k = 0; k < 2 * n; ++k) (void)tracker.process(next());  // warm up: buffers, particle count
  StageTimes sum;
  double particles = 0;
  for (auto _ : state) {
    const TrackerResult& r = tracker.process(next());
    sum.ego += r.times.ego;
    sum.compensation += r.times.compensation;
    sum.filter += r.times.filter;
    sum.clusters += r.times.clusters;
    sum.tracks += r.times.tracks;
    particles += static_cast<double>(r.particles.size());
    benchmark::DoNotOptimize(r.tracks.data());
  }
  const auto frames = static_cast<double>(state.iterations());
  state.SetItemsProcessed(state.iterations());
  state.counters["ego_ms"] = sum.ego / frames;
  state.counters["comp_ms"] = sum.compensation / frames;
  state.counters["filter_ms"] = sum.filter / frames;
  state.counters["cluster_ms"] = sum.clusters / frames;
  state.counters["tracks_ms"] = sum.tracks / frames;
  state.counters["particles"] = particles / frames;
}

}  // namespace

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  for (cv::Size size : {cv::Size(320, 240), cv::Size(640, 480)}) {
    for (int threads : {1, 2}) {
      benchmark::RegisterBenchmark(fmt::format("Pipeline/{}x{}/threads:{}", size.width, size.height, threads).c_str(),
                                   pipeline, size, threads)
          ->Unit(benchmark::kMillisecond)
          ->UseRealTime();
    }
  }
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
