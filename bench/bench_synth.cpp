// Synthetic generator speed (tests generate many sequences).
#include <benchmark/benchmark.h>

#include "egotrack/synthetic/planar_scene.hpp"

namespace {

void BM_GenerateSynthetic(benchmark::State& state) {
  egotrack::SynthConfig c;  // 60 frames of 320x240, 3 objects
  c.camera = static_cast<egotrack::CameraMotion>(state.range(0));
  for (auto _ : state) {
    auto s = egotrack::generate_synthetic(c);
    benchmark::DoNotOptimize(s.frames.back().gray.data);
  }
  state.SetLabel(std::string(egotrack::to_string(c.camera)));
  state.counters["frames/s"] = benchmark::Counter(static_cast<double>(c.frames) * static_cast<double>(state.iterations()),
                                                  benchmark::Counter::kIsRate);
}
BENCHMARK(BM_GenerateSynthetic)
    ->Arg(static_cast<int>(egotrack::CameraMotion::Mixed))
    ->Arg(static_cast<int>(egotrack::CameraMotion::Forward))
    ->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
