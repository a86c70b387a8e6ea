// egotrack detect: Thoduka et al.'s threshold detector, without the particle filter. Per frame:
// ego-motion (Fourier-Mellin by default), the compensated difference, the threshold detector; the
// boxes go to a MOTChallenge file with id -1, so `egotrack eval` scores them.
#include <chrono>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include "cli.hpp"
#include "cli_common.hpp"
#include "config_file.hpp"
#include "egotrack/evidence/compensation.hpp"
#include "egotrack/evidence/threshold_detector.hpp"
#include "egotrack/registration/estimator.hpp"
#include "egotrack/core/error.hpp"
#include "egotrack/core/timing.hpp"
#include "egotrack/registration/fourier_mellin.hpp"
#include "egotrack/io/frame_sequence.hpp"
#include "egotrack/io/ego_csv.hpp"
#include "egotrack/io/mot.hpp"
#include "progress.hpp"
#include "run_control.hpp"

namespace egotrack::cli {
namespace {

namespace fs = std::filesystem;

struct DetectOptions {
  std::string input;
  std::string boxes = "boxes.txt";
  std::string ego;
  bool strict = false;
  SequenceOptions sequence;
  TrackerOverrides overrides;
  double threshold = -1;  // < 0: from the config
  int min_pixels = -1;
  std::string edge_source;
  bool no_edge_mask = false;
};

std::unique_ptr<EgoMotionEstimator> make_any_estimator(const EstimatorConfig& config) {
  if (config.kind == EstimatorKind::FourierMellin) return make_fourier_mellin_estimator(config);
  return make_estimator(config);
}

void run_detect(const DetectOptions& o) {
  StopRequest::install();
  TrackerOverrides overrides = o.overrides;
  // Thoduka et al.'s pipeline registers with Fourier-Mellin unless told otherwise.
  if (overrides.estimator.empty() && overrides.config_file.empty()) overrides.estimator = "fourier-mellin";
  const TrackerConfig config = overrides.apply();
  // detection.* from --config / --set, then the flags.
  DetectionConfig dc = load_effective_config(o.overrides.config_file, o.overrides.sets).detection;
  if (o.threshold >= 0) dc.threshold = o.threshold;
  if (o.min_pixels >= 0) dc.min_pixels = o.min_pixels;
  if (!o.edge_source.empty()) dc.edge_source = parse_edge_mask_source(o.edge_source);
  if (o.no_edge_mask) dc.edge_mask = false;
  validate(dc);

  const fs::path input(o.input);
  if (!fs::exists(input)) throw InputError(fmt::format("{}: no such file or folder", input.string()));
  FrameSequence frames(input, o.sequence.frame_options(o.strict));
  frames.set_warning_handler([](const std::string& w) { spdlog::warn("{}", w); });
  if (frames.size() < 2) {
    throw InputError(fmt::format("{}: needs at least two frames, found {}", input.string(), frames.size()));
  }

  auto estimator = make_any_estimator(config.ego);
  Compensator compensator(config.compensation);
  ThresholdDetector detector(dc);
  MotWriter boxes_out(o.boxes);
  std::optional<EgoCsvWriter> ego_out;
  if (!o.ego.empty()) ego_out.emplace(o.ego);

  const std::string name = sequence_name(input);
  Progress progress(name, frames.size(), !global_options().quiet);
  const auto start = std::chrono::steady_clock::now();
  std::optional<Frame> prev;
  int processed = 0, boxes_written = 0, ego_failures = 0;
  double ms_ego = 0, ms_comp = 0, ms_detect = 0;
  while (auto frame = frames.next()) {
    ++processed;
    if (prev) {
      const auto t0 = Clock::now();
      const EgoMotion ego = estimator->estimate(*prev, *frame);
      const auto t1 = Clock::now();
      const MotionEvidence& evidence = compensator.compute(*prev, *frame, ego);
      const auto t2 = Clock::now();
      const auto found = detector.detect(evidence, *frame);
      const auto t3 = Clock::now();
      ms_ego += ms_between(t0, t1);
      ms_comp += ms_between(t1, t2);
      ms_detect += ms_between(t2, t3);
      if (!ego.ok) {
        ++ego_failures;
        spdlog::debug("frame {}: ego-motion not ok ({}), no detections", frame->index, ego.message);
      }
      for (const auto& b : found) {
        // Confidence: the mean compensated difference inside the box.
        const double conf = evidence.window_mean(static_cast<int>(b.x), static_cast<int>(b.y),
                                                 static_cast<int>(b.x + b.width), static_cast<int>(b.y + b.height));
        boxes_out.write(BoxRecord{frame->index, -1, scale_box(b, frames.to_input_scale()), conf, -1});
        ++boxes_written;
      }
      if (ego_out) ego_out->write(frame->index, ego);
      // Flushed per frame, so an interrupted run keeps every frame it finished.
      boxes_out.flush();
      if (ego_out) ego_out->flush();
    }
    prev = std::move(frame);
    progress.update(processed);
    if (StopRequest::requested()) {
      spdlog::warn("{}: interrupted after frame {}; closing outputs", name, prev->index);
      break;
    }
  }
  progress.finish();
  boxes_out.close();
  if (ego_out) ego_out->close();
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  const int pairs = std::max(1, processed - 1);
  fmt::print("{}: {} frames, {} boxes in {:.1f} s; per frame: ego-motion {:.2f} ms ({}), compensation {:.2f} ms, "
             "detection {:.2f} ms{} -> {}\n",
             name, processed, boxes_written, seconds, ms_ego / pairs, estimator->name(), ms_comp / pairs,
             ms_detect / pairs, ego_failures ? fmt::format(", {} frames without ego-motion", ego_failures) : "",
             o.boxes);
}

void setup(CLI::App& app) {
  auto o = std::make_shared<DetectOptions>();
  auto* cmd = app.add_subcommand(
      "detect",
      "Detect moving objects with Thoduka et al.'s threshold detector (no particle filter); boxes as MOTChallenge");
  cmd->add_option("INPUT", o->input, "Folder of frames or video file")->required();
  cmd->add_option("--boxes", o->boxes, "Write the detections (MOTChallenge, id -1) here")->capture_default_str();
  cmd->add_option("--ego", o->ego, "Write the ego-motion CSV here");
  cmd->add_option("--threshold", o->threshold,
                  "Lowest threshold on the compensated difference, in (0, 1) (default: detection.threshold, 0.06)");
  cmd->add_option("--edge-source", o->edge_source, "Where straight edges are found: threshold (default) or frame");
  cmd->add_flag("--no-edge-mask", o->no_edge_mask, "Do not mask straight edges out of the difference");
  cmd->add_option("--min-pixels", o->min_pixels, "Drop blobs with fewer foreground pixels (default 40)");
  cmd->add_flag("--strict", o->strict, "An unreadable frame is an error (default: skipped with a warning)");
  add_sequence_options(*cmd, o->sequence);
  add_tracker_options(*cmd, o->overrides);
  cmd->footer("The estimator defaults to fourier-mellin (Thoduka et al.'s registration) unless --estimator or "
              "--config says otherwise;\n"
              "the detector reads detection.* from --config / --set, then the flags above.");
  cmd->callback([o] {
    setup_logging(global_options().verbosity, global_options().quiet);
    run_detect(*o);
  });
}

const bool registered = register_command(15, setup);

}  // namespace
}  // namespace egotrack::cli
