// The soak: the whole pipeline (Tracker, rendering included) over a long generated sequence,
// resident memory sampled as it goes, so that a leak or an ever-growing buffer shows as growth
// between the peak after the first 150 frames and the peak at the end (issue 18: <= 8 MB over
// 10 000 frames). Not a Google Benchmark: one long run, its numbers printed.
//
//   build/bin/bench_soak [FRAMES=10000] [WIDTHxHEIGHT=160x120]
//
// The frames are a generated sequence of 200 frames played forwards and backwards in turn
// (indices keep increasing), so memory holds 200 frames, not 10 000, and the camera motion
// never jumps.
#include <sys/resource.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <string>
#include <vector>

#include <benchmark/benchmark.h>

#include "egotrack/synthetic/planar_scene.hpp"
#include "egotrack/tracker.hpp"
#include "egotrack/video/render.hpp"

namespace {

double peak_rss_mb() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return static_cast<double>(usage.ru_maxrss) / 1024.0;  // KiB on Linux
}

double current_rss_mb() {
  std::ifstream statm("/proc/self/statm");
  long pages = 0, resident = 0;
  statm >> pages >> resident;
  return static_cast<double>(resident) * static_cast<double>(sysconf(_SC_PAGESIZE)) / (1024.0 * 1024.0);
}

}  // namespace

int main(int argc, char** argv) {
  using namespace egotrack;
  const int frames = argc > 1 ? std::atoi(argv[1]) : 10000;
  int w = 160, h = 120;
  if (argc > 2 && std::sscanf(argv[2], "%dx%d", &w, &h) != 2) {
    std::fprintf(stderr, "usage: bench_soak [FRAMES] [WIDTHxHEIGHT]\n");
    return 2;
  }
  SynthConfig sc;
  sc.frames = 200;
  sc.size = {w, h};
  sc.objects = 3;
  const SynthSequence seq = generate_synthetic(sc);
  const int n = static_cast<int>(seq.frames.size());

  TrackerConfig config;
  config.threads = 1;
  Tracker tracker(config);
  RenderConfig rc;
  rc.panels = true;
  Renderer renderer(rc);

  double after_150 = 0.0;
  std::printf("frame,current_rss_mb,peak_rss_mb\n");
  Frame frame;
  for (int i = 0; i < frames; ++i) {
    // 0, 1, ..., n-1, n-2, ..., 1, 0, 1, ...: a ping-pong over the generated frames.
    const int period = 2 * (n - 1);
    const int k = i % period;
    frame = seq.frames[static_cast<std::size_t>(k < n ? k : period - k)];
    frame.index = i + 1;
    const TrackerResult& r = tracker.process(frame);
    const cv::Mat& image = renderer.render({frame, r.evidence, r.particles, r.clusters, r.tracks, 10.0, &r.ego});
    benchmark::DoNotOptimize(image.data);
    if (i + 1 == 150) after_150 = peak_rss_mb();
    if ((i + 1) % 500 == 0 || i + 1 == 150) std::printf("%d,%.1f,%.1f\n", i + 1, current_rss_mb(), peak_rss_mb());
  }
  const double end = peak_rss_mb();
  std::printf("soak: %d frames at %dx%d, peak RSS %.1f MB after 150 frames, %.1f MB after %d: growth %.1f MB\n", frames,
              w, h, after_150, end, frames, end - after_150);
  return 0;
}
