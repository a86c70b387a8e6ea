// egotrack detect: Thoduka et al.'s threshold detector, without the particle filter. Per frame:
// ego-motion (Fourier-Mellin by default), the compensated difference, the threshold detector; the
// boxes go to a MOTChallenge file with id -1, so `egotrack eval` scores them.
#include <filesystem>
#include <memory>
#include <optional>
#include <string>

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include "cli.hpp"
#include "cli_common.hpp"
#include "egotrack/config.hpp"
#include "egotrack/core/error.hpp"
#include "egotrack/core/timing.hpp"
#include "egotrack/detector.hpp"
#include "egotrack/io/frame_sequence.hpp"
#include "egotrack/io/ego_csv.hpp"
#include "egotrack/io/mot.hpp"
#include "progress.hpp"
#include "run_control.hpp"
#include "track_outputs.hpp"

namespace egotrack::cli {
namespace {

/// What `egotrack detect` is given: input, outputs, the detector's flags.
struct DetectOptions {
  std::string input;
  std::string boxes = "boxes.txt";
  std::string ego;
  SequenceOptions sequence;
  TrackerOverrides overrides;
  std::string edge_source;
  bool no_edge_mask = false;
};

void run_detect(const DetectOptions& o) {
  StopRequest::install();
  TrackerOverrides overrides = o.overrides;
  // Thoduka et al.'s pipeline registers with Fourier-Mellin unless told otherwise.
  if (overrides.estimator.empty() && overrides.config_file.empty()) overrides.estimator = "fourier-mellin";
  Config config = overrides.apply();
  // detection.* from --config / --set, then the flags.
  if (!o.edge_source.empty()) config.detection.edge_source = parse_enum<EdgeMaskSource>(o.edge_source);
  if (o.no_edge_mask) config.detection.edge_mask = false;

  const fs::path input(o.input);
  if (!fs::exists(input)) throw InputError(fmt::format("{}: no such file or folder", input.string()));
  FrameSequence frames(input, o.sequence.frame_options(config));
  frames.set_warning_handler([](const std::string& w) { spdlog::warn("{}", w); });
  if (frames.size() < 2) {
    throw InputError(fmt::format("{}: needs at least two frames, found {}", input.string(), frames.size()));
  }

  // As in track: outputs that clash with each other or with the input fail before the run,
  // and the folders written to are locked for it.
  check_output_paths({{"boxes (--boxes)", o.boxes}, {"ego CSV (--ego)", o.ego}}, {}, {{"INPUT", input}});
  OutputPlan lock_plan;
  lock_plan.tracks = o.boxes;
  lock_plan.ego = o.ego;
  const OutputLock lock(lock_plan);

  Detector detector(config);
  MotWriter boxes_out(o.boxes);
  std::optional<EgoCsvWriter> ego_out;
  if (!o.ego.empty()) ego_out.emplace(o.ego);

  const std::string name = sequence_name(input);
  Progress progress(name, frames.size(), !global_options().quiet);
  const auto start = Clock::now();
  int processed = 0, boxes_written = 0, ego_failures = 0, last = 0;
  DetectorTimes sum;
  while (auto frame = frames.next()) {
    ++processed;
    const DetectorResult& r = detector.process(*frame);
    last = r.frame;
    if (!r.first) {
      sum.ego += r.times.ego;
      sum.compensation += r.times.compensation;
      sum.detection += r.times.detection;
      if (!r.ego.ok) {
        ++ego_failures;
        spdlog::debug("frame {}: ego-motion not ok ({}), no detections", r.frame, r.ego.message);
      }
      for (BoxRecord b : r.boxes) {
        b.box = scale_box(b.box, frames.to_input_scale());
        boxes_out.write(b);
        ++boxes_written;
      }
      if (ego_out) ego_out->write(r.frame, r.ego);
      // Flushed per frame, so an interrupted run keeps every frame it finished.
      boxes_out.flush();
      if (ego_out) ego_out->flush();
    }
    progress.update(processed);
    if (StopRequest::requested()) {
      spdlog::warn("{}: interrupted after frame {}; closing outputs", name, last);
      break;
    }
  }
  progress.finish();
  const bool interrupted = StopRequest::requested();
  if (!interrupted) {
    // Both files are renamed into place, or neither (a second signal waits for the renames).
    const SignalsHeld held;
    boxes_out.flush();
    if (ego_out) ego_out->flush();
    boxes_out.close();
    if (ego_out) ego_out->close();
  }
  // Interrupted: the writers' destructors keep "<boxes>.part" (and the ego CSV's), so a
  // complete output of an earlier run under the final name is never replaced by a partial one.
  const double seconds = ms_since(start) / 1000.0;
  const int pairs = std::max(1, processed - 1);
  fmt::print("{}: {} frames, {} boxes in {:.1f} s; per frame: ego-motion {:.2f} ms ({}), compensation {:.2f} ms, "
             "detection {:.2f} ms{} -> {}\n",
             name, processed, boxes_written, seconds, sum.ego / pairs, detector.estimator_name(),
             sum.compensation / pairs, sum.detection / pairs,
             ego_failures ? fmt::format(", {} frames without ego-motion", ego_failures) : "",
             interrupted ? o.boxes + ".part (interrupted)" : o.boxes);
  if (interrupted) throw interrupted_error();
}

void setup(CLI::App& app) {
  auto o = std::make_shared<DetectOptions>();
  auto* cmd = app.add_subcommand(
      "detect",
      "Detect moving objects with Thoduka et al.'s threshold detector (no particle filter); boxes as MOTChallenge");
  cmd->add_option("INPUT", o->input, "Folder of frames or video file")->required();
  cmd->add_option("--boxes", o->boxes, "Write the detections (MOTChallenge, id -1) here")->capture_default_str();
  cmd->add_option("--ego", o->ego, "Write the ego-motion CSV here");
  add_key_option(*cmd, o->overrides, "--threshold", "detection.threshold",
                 "Lowest threshold on the compensated difference, in (0, 1) (default: detection.threshold, 0.06)");
  cmd->add_option("--edge-source", o->edge_source, "Where straight edges are found: threshold (default) or frame");
  cmd->add_flag("--no-edge-mask", o->no_edge_mask, "Do not mask straight edges out of the difference");
  add_key_option(*cmd, o->overrides, "--min-pixels", "detection.min_pixels",
                 "Drop blobs with fewer foreground pixels (default 40)");
  add_sequence_options(*cmd, o->sequence);
  add_tracker_options(*cmd, o->overrides);
  cmd->footer("The estimator defaults to fourier-mellin (Thoduka et al.'s registration) unless --estimator or "
              "--config says otherwise;\n"
              "the detector reads detection.* from --config / --set, then the flags above.");
  cmd->callback([o] { with_logging([&] { run_detect(*o); }); });
}

const bool registered = register_command(15, setup);

}  // namespace
}  // namespace egotrack::cli
