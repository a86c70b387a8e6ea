// egotrack track: run the tracker over a sequence (or a dataset root of sequences) and write
// the overlay video, tracks (MOTChallenge and JSON lines), the ego-motion CSV and a summary.
#include <filesystem>
#include <fstream>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <nlohmann/json.hpp>
#include <spdlog/spdlog.h>

#include "cli.hpp"
#include "cli_common.hpp"
#include "egotrack/config.hpp"
#include "egotrack/core/error.hpp"
#include "egotrack/core/timing.hpp"
#include "egotrack/io/atomic_file.hpp"
#include "egotrack/io/calibration.hpp"
#include "egotrack/io/frame_sequence.hpp"
#include "egotrack/io/imu_log.hpp"
#include "egotrack/tracker.hpp"
#include "frame_input.hpp"
#include "progress.hpp"
#include "run_control.hpp"
#include "track_outputs.hpp"

namespace egotrack::cli {
namespace {

/// What `egotrack track` is given: input, sensors, outputs and rendering.
struct TrackOptions {
  std::string input;
  std::string topic;               // --topic: a rosbag's image topic (ROS build)
  std::string out_dir;             // -o: the output folder (single input) or root (dataset)
  std::string ego, tracks, jsonl;  // explicit single files
  std::string video, frames_dir;
  std::string imu, intrinsics;  // for --estimator epipolar
  std::string right, stereo_calib;       // Min & Huang's stereo residual flow
  std::string evidence;                  // residual-flow | difference (default: by --right)
  std::string stereo_boxes, stereo_motion;
  bool panels = false;
  bool no_video = false;
  SequenceOptions sequence;
  TrackerOverrides overrides;
  RenderConfig render;
};

OutputPlan plan_outputs(const TrackOptions& o, const fs::path& input, bool dataset, const std::string& name) {
  OutputPlan plan;
  const bool explicit_files = !o.ego.empty() || !o.tracks.empty() || !o.jsonl.empty() || !o.video.empty();
  if (!explicit_files || !o.out_dir.empty() || dataset) {
    fs::path root = o.out_dir.empty() ? fs::path("out") : fs::path(o.out_dir);
    plan.dir = (dataset || o.out_dir.empty()) ? root / name : root;
    plan.ego = plan.dir / "ego.csv";
    plan.tracks = plan.dir / "tracks.txt";
    plan.jsonl = plan.dir / "tracks.jsonl";
    if (!o.no_video) plan.video = plan.dir / "overlay.mp4";
    plan.summary = plan.dir / "summary.json";
  }
  // An explicit flag writes that file where it is given (for a dataset, beside the others).
  auto pick = [&](const std::string& flag, fs::path& slot) {
    if (flag.empty()) return;
    slot = dataset ? plan.dir / fs::path(flag).filename() : fs::path(flag);
  };
  pick(o.ego, plan.ego);
  pick(o.tracks, plan.tracks);
  pick(o.jsonl, plan.jsonl);
  pick(o.video, plan.video);
  if (!o.right.empty() && !plan.dir.empty()) {
    plan.stereo_boxes = plan.dir / "stereo_boxes.txt";
    plan.stereo_motion = plan.dir / "stereo_motion.csv";
  }
  pick(o.stereo_boxes, plan.stereo_boxes);
  pick(o.stereo_motion, plan.stereo_motion);
  if (!o.frames_dir.empty()) plan.frames_dir = dataset ? fs::path(o.frames_dir) / name : fs::path(o.frames_dir);
  (void)input;
  return plan;
}

constexpr std::string_view kStereoEvidence = "residual-flow";

/// Whether the stereo path runs, from --evidence and --right / --stereo-calib; a mono
/// --evidence sets evidence.kind.
bool stereo_requested(const TrackOptions& o, Config& config) {
  const bool stereo_inputs = !o.right.empty() || !o.stereo_calib.empty();
  if (!o.evidence.empty() && o.evidence != kStereoEvidence) {
    const auto kind = enum_from_string<EvidenceKind>(o.evidence);
    if (!kind) {
      throw ConfigError(fmt::format("--evidence '{}' must be {} (mono) or {} (stereo)", o.evidence,
                                    enum_choices<EvidenceKind>(), kStereoEvidence));
    }
    if (stereo_inputs) {
      throw ConfigError(fmt::format("--right and --stereo-calib need --evidence residual-flow ({} is a mono model)", o.evidence));
    }
    config.evidence.kind = *kind;
  }
  if (!stereo_inputs && o.evidence != "residual-flow") return false;
  if (o.right.empty() || o.stereo_calib.empty()) {
    throw ConfigError("--evidence residual-flow needs --right RIGHT and --stereo-calib FILE together");
  }
  return true;
}

/// What the rig gives besides the left frames, read from --imu, --intrinsics, --stereo-calib.
Sensors read_sensors(const TrackOptions& o, const TrackerConfig& config) {
  Sensors sensors;
  if (!o.imu.empty() || !o.intrinsics.empty()) {
    if (o.imu.empty() || o.intrinsics.empty()) throw ConfigError("--imu and --intrinsics go together");
    if (config.ego.kind != EstimatorKind::Epipolar) throw ConfigError("--imu needs --estimator epipolar");
    sensors.intrinsics = read_intrinsics(o.intrinsics);
    sensors.imu = read_imu_csv(o.imu);
  }
  if (!o.right.empty()) sensors.stereo = read_stereo_calib(o.stereo_calib);
  return sensors;
}

/// Runs one sequence; returns its summary (also written to plan.summary).
json run_sequence(const TrackOptions& o, const Config& config, const fs::path& input, const OutputPlan& plan,
                  const std::string& name) {
  FrameSequence frames = open_frames(input, o.topic, o.sequence.frame_options());
  frames.set_warning_handler([](const std::string& w) { spdlog::warn("{}", w); });
  if (frames.size() < 2) {
    throw InputError(fmt::format("{}: needs at least two frames, found {}", input.string(), frames.size()));
  }
  if (!plan.dir.empty()) fs::create_directories(plan.dir);

  Tracker tracker(config, read_sensors(o, config));
  // The stereo path's right frames, read in step with the left ones.
  std::optional<FrameSequence> right_frames;
  if (tracker.stereo()) {
    const fs::path right(o.right);
    if (!fs::exists(right)) throw InputError(fmt::format("{}: no such file or folder (--right)", right.string()));
    right_frames.emplace(right, o.sequence.frame_options());
    right_frames->set_warning_handler([](const std::string& w) { spdlog::warn("{}", w); });
    if (right_frames->size() != frames.size()) {
      throw InputError(fmt::format("{}: {} right frames, but {} has {} left frames", right.string(), right_frames->size(),
                                   input.string(), frames.size()));
    }
  }

  RenderConfig render_config = config.render;
  render_config.panels = render_config.panels || o.panels;
  TrackOutputs outputs(plan, render_config, frames.fps() > 0 ? frames.fps() : 10.0);

  Progress progress(name, frames.size(), !global_options().quiet);
  const auto start = Clock::now();
  StageStats stats;
  int processed = 0, ego_failures = 0;
  double fps_smoothed = 0.0;
  bool interrupted = false;
  while (auto frame = frames.next()) {
    const auto t_frame = Clock::now();
    const TrackerResult* result = nullptr;
    if (right_frames) {
      auto right_frame = right_frames->next();
      if (!right_frame) {
        throw InputError(fmt::format("{}: no right frame for left frame {} ({})", o.right, frame->index, frame->source));
      }
      result = &tracker.process(*frame, *right_frame);
    } else {
      result = &tracker.process(*frame);
    }
    const TrackerResult& r = *result;
    ++processed;
    stats.add(r);
    if (!r.first && !r.ego.ok) ++ego_failures;
    outputs.write(*frame, r, frames.to_input_scale(), fps_smoothed);
    const double ms = ms_since(t_frame);
    const double fps_now = ms > 0 ? 1000.0 / ms : 0.0;
    fps_smoothed = fps_smoothed == 0.0 ? fps_now : 0.9 * fps_smoothed + 0.1 * fps_now;
    progress.update(processed);
    if (StopRequest::requested()) {
      interrupted = true;
      spdlog::warn("{}: interrupted after frame {}; closing outputs", name, r.frame);
      break;
    }
  }
  progress.finish();
  const double seconds = ms_since(start) / 1000.0;

  json summary{{"sequence", name},
               {"input", input.string()},
               {"frames", processed},
               {"seconds", seconds},
               {"fps", seconds > 0 ? processed / seconds : 0.0},
               {"stages", stats.to_json()},
               {"evidence", tracker.stereo() ? kStereoEvidence : to_string(config.evidence.kind)},
               {"ego_failures", ego_failures},
               {"tracks", outputs.confirmed_tracks()},
               {"interrupted", interrupted},
               {"outputs", outputs.close()},
               {"config", config_to_json(config)}};
  if (!plan.summary.empty()) {
    AtomicFile out(plan.summary);
    out.stream() << summary.dump(2) << '\n';
    out.commit();
  }
  return summary;
}

void run_track(const TrackOptions& o) {
  StopRequest::install();
  Config app_config = o.overrides.apply();
  const bool with_stereo = stereo_requested(o, app_config);
  const fs::path input(o.input);
  if (!fs::exists(input)) throw InputError(fmt::format("{}: no such file or folder", input.string()));
  if (with_stereo) {
    (void)read_stereo_calib(o.stereo_calib);  // a missing or unparsable file fails before any output
    if (!fs::exists(o.right)) throw InputError(fmt::format("{}: no such file or folder (--right)", o.right));
  }

  const bool dataset = fs::is_directory(input) && FrameSequence::is_dataset_root(input);
  if (dataset && with_stereo) throw ConfigError("--right takes one sequence, not a dataset root");
  std::vector<std::pair<std::string, fs::path>> sequences;
  if (dataset) {
    for (const auto& entry : fs::directory_iterator(input)) {
      const auto name = entry.path().filename().string();
      if (!entry.is_directory() || name.empty() || name[0] == '.') continue;
      if (FrameSequence::list_images(entry.path()).empty()) continue;
      sequences.emplace_back(name, entry.path());
    }
    std::sort(sequences.begin(), sequences.end());
  } else {
    sequences.emplace_back(sequence_name(input), input);
  }

  json combined = json::array();
  for (const auto& [name, path] : sequences) {
    const OutputPlan plan = plan_outputs(o, input, dataset, name);
    const json s = run_sequence(o, app_config, path, plan, name);
    combined.push_back(s);
    fmt::print("{}: {} frames in {:.1f} s ({:.1f} frames/s), {} tracks{}{}\n", name, s["frames"].get<int>(),
               s["seconds"].get<double>(), s["fps"].get<double>(), s["tracks"].get<std::size_t>(),
               plan.dir.empty() ? "" : " -> " + plan.dir.string(), s["interrupted"].get<bool>() ? " (interrupted)" : "");
    if (StopRequest::requested()) break;
  }
  if (dataset) {
    const fs::path root = o.out_dir.empty() ? fs::path("out") : fs::path(o.out_dir);
    fs::create_directories(root);
    json summary{{"input", input.string()}, {"sequences", combined}};
    int frames = 0;
    double seconds = 0;
    for (const auto& s : combined) {
      frames += s["frames"].get<int>();
      seconds += s["seconds"].get<double>();
    }
    summary["frames"] = frames;
    summary["seconds"] = seconds;
    summary["fps"] = seconds > 0 ? frames / seconds : 0.0;
    AtomicFile out(root / "summary.json");
    out.stream() << summary.dump(2) << '\n';
    out.commit();
    fmt::print("{} sequences, {} frames, {:.1f} frames/s -> {}\n", combined.size(), frames,
               seconds > 0 ? frames / seconds : 0.0, (root / "summary.json").string());
  }
}

void setup(CLI::App& app) {
  auto o = std::make_shared<TrackOptions>();
  auto* cmd = app.add_subcommand("track", "Track independently moving objects in a sequence, a video or a dataset root");
  cmd->add_option("INPUT", o->input,
                  "Folder of frames, video file, or dataset root holding one folder of frames per sequence")
      ->required();
  cmd->add_option("--topic", o->topic,
                  "INPUT is a rosbag: read this sensor_msgs/Image topic, with its time stamps (ROS build only)");
  cmd->add_option("-o,--output", o->out_dir,
                  "Output folder (default out/<input name>/; for a dataset root, DIR/<sequence>/)");
  cmd->add_option("--ego", o->ego, "Write the ego-motion CSV here");
  cmd->add_option("--tracks", o->tracks, "Write confirmed tracks (MOTChallenge) here");
  cmd->add_option("--json", o->jsonl, "Write one JSON object per frame (tracks, clusters) here");
  cmd->add_option("--video", o->video, "Write the overlay video here (.mp4 H.264, or .avi MJPG)");
  cmd->add_flag("--no-video", o->no_video, "Do not render the overlay video");
  cmd->add_flag("--panels", o->panels, "Render uncompensated difference | compensated difference | particles");
  cmd->add_option("--frames-dir", o->frames_dir, "Also write the rendered frames as PNG into this folder");
  cmd->add_option("--imu", o->imu, "IMU log (frame,qw,qx,qy,qz,tx,ty,tz) for --estimator epipolar");
  cmd->add_option("--intrinsics", o->intrinsics, "Camera intrinsics K (OpenCV YAML) for --estimator epipolar");
  cmd->add_option("--right", o->right,
                  "Right camera's frames (folder or video, rectified) for Min & Huang's stereo residual flow");
  cmd->add_option("--stereo-calib", o->stereo_calib, "Stereo calibration (OpenCV YAML: K, baseline in metres)");
  cmd->add_option("--evidence", o->evidence,
                  fmt::format("Motion evidence: {} (mono; default evidence.kind), or residual-flow (stereo, the default "
                              "with --right)",
                              enum_choices<EvidenceKind>()));
  cmd->add_option("--stereo-boxes", o->stereo_boxes,
                  "Write Min & Huang's residual-flow boxes (MOTChallenge, id -1) here");
  cmd->add_option("--stereo-motion", o->stereo_motion, "Write the stereo odometry (frame,ok,V,W,...) CSV here");
  add_sequence_options(*cmd, o->sequence);
  add_tracker_options(*cmd, o->overrides);
  cmd->callback([o] { with_logging([&] { run_track(*o); }); });
}

const bool registered = register_command(10, setup);

}  // namespace
}  // namespace egotrack::cli
