// Renderer and video/PNG output cost per frame, at 320x240 and 640x480 input.
//   build/bin/bench_render --benchmark_min_time=0.5
#include <benchmark/benchmark.h>

#include <filesystem>

#include <opencv2/imgproc.hpp>

#include "../tests/support/render_fixture.hpp"
#include "egotrack/video/render.hpp"
#include "egotrack/video/video_writer.hpp"

using namespace egotrack;

namespace {

cv::Size size_arg(const benchmark::State& s) { return {static_cast<int>(s.range(0)), static_cast<int>(s.range(0)) * 3 / 4}; }

// The scene's particles, resampled to `n` (positions kept, so the look stays the same).
std::vector<Particle> particles(const test::RenderScene& scene, int n) {
  std::vector<Particle> out;
  for (int i = 0; i < n; ++i) out.push_back(scene.particles[static_cast<std::size_t>(i) % scene.particles.size()]);
  return out;
}

void BM_Render(benchmark::State& s) {
  const auto scene = test::make_render_scene(size_arg(s));
  const auto ps = particles(scene, static_cast<int>(s.range(1)));
  RenderConfig cfg;
  cfg.panels = s.range(2) != 0;
  Renderer r(cfg);
  RenderInput in{scene.frame, &scene.evidence, ps, scene.clusters, scene.tracks, scene.fps, &scene.ego};
  for (auto _ : s) benchmark::DoNotOptimize(r.render(in).data);
  s.counters["frames/s"] = benchmark::Counter(static_cast<double>(s.iterations()), benchmark::Counter::kIsRate);
}
// args: input width, particles, panels
BENCHMARK(BM_Render)->Args({320, 2000, 0})->Args({320, 5000, 0})->Args({320, 5000, 1})->Args({640, 5000, 0})->Args({640, 5000, 1})->Unit(benchmark::kMillisecond);

// What the particle drawing would cost with cv::circle per particle (the alternative to the
// renderer's precomputed disc), on the same 640x480 canvas.
void BM_ParticlesWithCvCircle(benchmark::State& s) {
  const auto scene = test::make_render_scene({320, 240});
  const auto ps = particles(scene, static_cast<int>(s.range(0)));
  cv::Mat canvas(480, 640, CV_8UC3, cv::Scalar::all(0));
  for (auto _ : s) {
    for (const Particle& p : ps) {
      cv::circle(canvas, cv::Point(cvRound(p.x * 2 + 0.5), cvRound(p.y * 2 + 0.5)), 2, cv::Scalar(0, 128, 255), cv::FILLED, cv::LINE_8);
    }
    benchmark::DoNotOptimize(canvas.data);
  }
}
BENCHMARK(BM_ParticlesWithCvCircle)->Arg(5000)->Unit(benchmark::kMillisecond);

// The renderer with only particles (frame copy + dots), for comparison with the above.
void BM_RenderParticlesOnly(benchmark::State& s) {
  const auto scene = test::make_render_scene({320, 240});
  const auto ps = particles(scene, static_cast<int>(s.range(0)));
  Renderer r{RenderConfig{}};
  RenderInput in{scene.frame, nullptr, ps};
  RenderInput empty{scene.frame};
  for (auto _ : s) benchmark::DoNotOptimize(r.render(s.range(0) ? in : empty).data);
}
BENCHMARK(BM_RenderParticlesOnly)->Arg(0)->Arg(5000)->Unit(benchmark::kMillisecond);

void BM_VideoSinkWrite(benchmark::State& s) {
  const auto scene = test::make_render_scene(size_arg(s));
  RenderConfig cfg;
  cfg.panels = s.range(1) != 0;
  Renderer r(cfg);
  const cv::Mat frame = r.render(scene.input()).clone();
  const auto dir = std::filesystem::temp_directory_path() / "egotrack_bench_render";
  VideoSink sink(dir / (s.range(2) ? "bench.avi" : "bench.mp4"), frame.size(), 15.0);
  for (auto _ : s) sink.write(frame);
  sink.close();
  std::filesystem::remove_all(dir);
  s.SetLabel(std::string(sink.codec()));
}
// args: input width, panels, mjpg
BENCHMARK(BM_VideoSinkWrite)->Args({320, 0, 0})->Args({320, 1, 0})->Args({320, 1, 1})->Unit(benchmark::kMillisecond)->Iterations(60);

void BM_PngSinkWrite(benchmark::State& s) {
  const auto scene = test::make_render_scene({320, 240});
  RenderConfig cfg;
  cfg.panels = true;
  Renderer r(cfg);
  const cv::Mat frame = r.render(scene.input()).clone();
  const auto dir = std::filesystem::temp_directory_path() / "egotrack_bench_png";
  {
    PngSink sink(dir, 1, static_cast<int>(s.range(0)));
    for (auto _ : s) sink.write(frame);
  }
  std::filesystem::remove_all(dir);
}
BENCHMARK(BM_PngSinkWrite)->Arg(1)->Arg(3)->Unit(benchmark::kMillisecond)->Iterations(20);

}  // namespace

BENCHMARK_MAIN();
