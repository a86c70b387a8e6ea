// Cost of evaluate() on a MOT17-sized sequence: frames x objects boxes, tracks jittered and
// re-identified every 40 frames (so the IDF1 assignment has many track ids), 5 % misses and
// 5 % clutter. Fixed seed.
#include <benchmark/benchmark.h>

#include <random>
#include <vector>

#include "egotrack/evaluation/metrics.hpp"

namespace {

using egotrack::BoxRecord;

void make_sequence(int frames, int objects, std::vector<BoxRecord>& gt, std::vector<BoxRecord>& tracks) {
  std::mt19937 rng(7);
  std::normal_distribution<double> jitter(0.0, 2.0);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  gt.clear();
  tracks.clear();
  for (int f = 1; f <= frames; ++f) {
    for (int k = 0; k < objects; ++k) {
      BoxRecord g;
      g.frame = f;
      g.id = k + 1;
      g.box = {20.0 * k + 0.5 * f, 100.0 + 3.0 * k, 40.0, 90.0};
      gt.push_back(g);
      if (u(rng) < 0.05) continue;  // missed
      BoxRecord t = g;
      t.id = 1000 * (f / 40) + k + 1;  // a new id every 40 frames
      t.box.x += jitter(rng);
      t.box.y += jitter(rng);
      t.object_class = -1;
      tracks.push_back(t);
    }
    if (u(rng) < 0.05 * objects) {
      BoxRecord c;
      c.frame = f;
      c.id = 900000 + f;
      c.box = {u(rng) * 1800.0, u(rng) * 1000.0, 40.0, 90.0};
      c.object_class = -1;
      tracks.push_back(c);
    }
  }
}

void BM_Evaluate(benchmark::State& state) {
  std::vector<BoxRecord> gt, tracks;
  make_sequence(static_cast<int>(state.range(0)), static_cast<int>(state.range(1)), gt, tracks);
  for (auto _ : state) {
    auto report = egotrack::evaluate(gt, tracks);
    benchmark::DoNotOptimize(report.mot.idf1);
  }
  state.counters["boxes"] = static_cast<double>(gt.size());
  state.counters["frames/s"] =
      benchmark::Counter(static_cast<double>(state.range(0)) * static_cast<double>(state.iterations()),
                         benchmark::Counter::kIsRate);
}
BENCHMARK(BM_Evaluate)->Args({100, 10})->Args({1000, 30})->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
