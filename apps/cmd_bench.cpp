// egotrack bench: the whole pipeline without rendering, frames/s per stage and end to end,
// with the RANSAC baseline timed on the same correspondences in the same run.
#include <algorithm>
#include <chrono>
#include <memory>
#include <string>
#include <vector>

#include <sys/resource.h>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "cli.hpp"
#include "cli_common.hpp"
#include "egotrack/core/error.hpp"
#include "egotrack/core/statistics.hpp"
#include "egotrack/evaluation/benchmark.hpp"
#include "egotrack/io/frame_sequence.hpp"
#include "egotrack/synthetic/planar_scene.hpp"
#include "egotrack/tracker.hpp"

namespace egotrack::cli {
namespace {

/// What `egotrack bench` is given: frames, their size and the passes.
struct BenchOptions {
  std::string input;
  std::string size = "320x240";
  int frames = 120;
  int repeat = 3;
  bool json_out = false;
  SequenceOptions sequence;
  TrackerOverrides overrides;
};

double peak_rss_mb() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return static_cast<double>(usage.ru_maxrss) / 1024.0;  // ru_maxrss is in KiB on Linux
}

/// The frames to run over, all in memory so that reading is not timed. With no input, a
/// generated sequence (mixed camera, 3 objects) whose true ego-motion is known.
struct BenchFrames {
  std::vector<Frame> frames;
  std::vector<Warp> ego_truth;  // empty for real input
  std::string source;
};

BenchFrames load_frames(const BenchOptions& o) {
  BenchFrames out;
  const cv::Size size = parse_size(o.size, "--size");
  if (o.frames < 2) throw ConfigError(fmt::format("--frames ({}) must be at least 2", o.frames));
  if (o.input.empty()) {
    SynthConfig c;
    c.frames = o.frames;
    c.size = size;
    c.objects = 3;
    c.camera = CameraMotion::Mixed;
    auto seq = generate_synthetic(c);
    out.frames = std::move(seq.frames);
    out.ego_truth = std::move(seq.ego_truth);
    out.source = fmt::format("generated ({}x{}, mixed camera, 3 objects)", size.width, size.height);
    return out;
  }
  auto options = o.sequence.frame_options();
  options.resize = size;
  FrameSequence seq(o.input, options);
  while (auto f = seq.next()) {
    out.frames.push_back(std::move(*f));
    if (static_cast<int>(out.frames.size()) >= o.frames) break;
  }
  if (out.frames.size() < 2) throw InputError(fmt::format("{}: needs at least two frames", o.input));
  out.source = o.input;
  return out;
}

void run_bench(const BenchOptions& o) {
  if (o.repeat < 2) throw ConfigError(fmt::format("--repeat ({}) must be at least 2 (the first pass warms up)", o.repeat));
  const TrackerConfig config = o.overrides.apply();
  const BenchFrames bench = load_frames(o);
  const cv::Size size = bench.frames.front().size();

  const PipelineTiming timing = time_pipeline(bench.frames, config, o.repeat);
  const FitComparison fits = compare_fits(bench.frames, config.ego, o.repeat, bench.ego_truth);
  std::vector<double> two_pass_times = fits.two_pass_ms, ransac_times = fits.ransac_ms;
  const double two_pass_ms = upper_median(two_pass_times), ransac_ms = upper_median(ransac_times);
  const int timed = timing.frames_timed;

  auto stage = [](double ms) { return json{{"ms", ms}, {"fps", ms > 0 ? 1000.0 / ms : 0.0}}; };
  const double e2e_ms = timing.end_to_end_ms;
  json result{{"source", bench.source},
              {"size", fmt::format("{}x{}", size.width, size.height)},
              {"frames_timed", timed},
              {"threads", config.threads},
              {"estimator", std::string(to_string(config.ego.kind))},
              {"model", std::string(to_string(config.ego.model))},
              {"mean_particles", timing.mean_particles},
              {"stages",
               {{"ego_motion", stage(timing.mean.ego)},
                {"compensation", stage(timing.mean.compensation)},
                {"particle_filter", stage(timing.mean.filter)},
                {"clusters", stage(timing.mean.clusters)},
                {"tracks", stage(timing.mean.tracks)}}},
              {"end_to_end_ms", e2e_ms},
              {"end_to_end_fps", e2e_ms > 0 ? 1000.0 / e2e_ms : 0.0},
              {"two_pass_fit_ms", two_pass_ms},
              {"ransac_fit_ms", ransac_ms},
              {"two_pass_over_ransac", ransac_ms > 0 ? two_pass_ms / ransac_ms : 0.0},
              {"peak_rss_mb", peak_rss_mb()}};
  if (!bench.ego_truth.empty()) {
    result["two_pass_grid_error_px"] = summarize(fits.two_pass_error).mean;
    result["ransac_grid_error_px"] = summarize(fits.ransac_error).mean;
  }
  if (o.json_out) {
    fmt::print("{}\n", result.dump(2));
    return;
  }
  fmt::print("egotrack bench: {} at {}, {} timed frames, threads {}, {} + particle filter (mean {:.0f} particles)\n",
             bench.source, result["size"].get<std::string>(), timed, config.threads == 0 ? "all" : std::to_string(config.threads),
             result["estimator"].get<std::string>() + " " + result["model"].get<std::string>(),
             result["mean_particles"].get<double>());
  fmt::print("  {:<18} {:>9} {:>10}\n", "stage", "ms/frame", "frames/s");
  for (const char* name : {"ego_motion", "compensation", "particle_filter", "clusters", "tracks"}) {
    const auto& s = result["stages"][name];
    fmt::print("  {:<18} {:>9.3f} {:>10.1f}\n", name, s["ms"].get<double>(), s["fps"].get<double>());
  }
  fmt::print("  {:<18} {:>9.3f} {:>10.1f}\n", "end to end", e2e_ms, result["end_to_end_fps"].get<double>());
  fmt::print("  fit on the same correspondences: two-pass {:.3f} ms, RANSAC {:.3f} ms (ratio {:.2f})",
             result["two_pass_fit_ms"].get<double>(), result["ransac_fit_ms"].get<double>(),
             result["two_pass_over_ransac"].get<double>());
  if (!bench.ego_truth.empty()) {
    fmt::print("; grid error two-pass {:.3f} px, RANSAC {:.3f} px", result["two_pass_grid_error_px"].get<double>(),
               result["ransac_grid_error_px"].get<double>());
  }
  fmt::print("\n  peak RSS {:.1f} MB\n", result["peak_rss_mb"].get<double>());
}

void setup(CLI::App& app) {
  auto o = std::make_shared<BenchOptions>();
  auto* cmd = app.add_subcommand("bench", "Frames/s per stage and end to end, without rendering");
  cmd->add_option("INPUT", o->input, "Folder of frames or video (default: a generated sequence)");
  cmd->add_option("--size", o->size, "Frame size WxH (input frames are resized)")->capture_default_str();
  cmd->add_option("--frames", o->frames, "Frames to use")->capture_default_str();
  cmd->add_option("--repeat", o->repeat, "Passes over the frames; the first warms up")->capture_default_str();
  cmd->add_flag("--json", o->json_out, "Print one JSON object (end_to_end_fps is the whole-pipeline rate)");
  add_sequence_options(*cmd, o->sequence);
  add_tracker_options(*cmd, o->overrides);
  cmd->callback([o] { run_bench(*o); });
}

const bool registered = register_command(60, setup);

}  // namespace
}  // namespace egotrack::cli
