// egotrack track: run the tracker over a sequence (or a dataset root of sequences) and write
// the overlay video, tracks (MOTChallenge and JSON lines), the ego-motion CSV and a summary.
#include <filesystem>
#include <fstream>
#include <memory>
#include <map>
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
#include "egotrack/core/statistics.hpp"
#include "egotrack/core/timing.hpp"
#include "egotrack/evaluation/evidence_separation.hpp"
#include "egotrack/io/atomic_file.hpp"
#include "egotrack/io/calibration.hpp"
#include "egotrack/io/dataset_layout.hpp"
#include "egotrack/io/frame_sequence.hpp"
#include "egotrack/io/frame_source.hpp"
#include "egotrack/io/imu_log.hpp"
#include "egotrack/io/mot.hpp"
#include "egotrack/io/object_masks.hpp"
#include "egotrack/tracker.hpp"
#include "frame_input.hpp"
#include "live_view.hpp"
#include "progress.hpp"
#include "run_control.hpp"
#include "track_inputs.hpp"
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
  std::string particles_out;             // --particles-out
  std::string score_evidence;            // --score-evidence: object masks (and gt.txt) to score the evidence by
  bool panels = false;
  bool no_video = false;
  std::string camera;            // --camera: a camera index or device instead of INPUT
  bool live = false;             // --live: play a video file through the live path
  bool show = false;             // --show: a window with the overlay
  double timeout = 10.0;         // --timeout: bounded waits of live inputs, seconds
  std::string shard;             // --shard I/N
  SequenceOptions sequence;
  TrackerOverrides overrides;
  RenderConfig render;
};

OutputPlan plan_outputs(const TrackOptions& o, const fs::path& input, bool dataset, const std::string& name) {
  OutputPlan plan;
  const bool explicit_files = !o.ego.empty() || !o.tracks.empty() || !o.jsonl.empty() || !o.video.empty() ||
                              !o.particles_out.empty();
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
  pick(o.particles_out, plan.particles);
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
  // --intrinsics alone: the essential-matrix path; --imu adds its motion prior and needs K.
  if (!o.imu.empty() && o.intrinsics.empty()) throw ConfigError("--imu needs --intrinsics (K turns its motion into F)");
  if (!o.intrinsics.empty()) {
    if (config.ego.kind != EstimatorKind::Epipolar) {
      throw ConfigError(fmt::format("{} needs --estimator epipolar", o.imu.empty() ? "--intrinsics" : "--imu"));
    }
    sensors.intrinsics = read_intrinsics(o.intrinsics, &sensors.intrinsics_size);
    if (!o.imu.empty()) sensors.imu = read_imu_csv(o.imu);
  }
  if (!o.right.empty()) sensors.stereo = read_stereo_calib(o.stereo_calib);
  return sensors;
}

/// --score-evidence: the evidence of every frame against its object mask (and its ground-truth
/// boxes, when the folder has a gt.txt), for summary.json's evidence_separation.
class EvidenceScorer {
 public:
  explicit EvidenceScorer(const fs::path& dir) {
    for (auto& m : list_object_masks(dir)) masks_.emplace(m.frame, std::move(m));
    if (fs::exists(dir / "gt.txt")) {
      for (const auto& b : read_mot(dir / "gt.txt")) {
        if (b.confidence > 0) boxes_[b.frame].push_back(b.box);
      }
    }
  }
  void add(const TrackerResult& r) {
    if (!r.evidence || r.evidence->diff.empty()) return;
    const auto it = masks_.find(r.frame);
    if (it == masks_.end()) return;
    const cv::Mat mask = read_object_mask(it->second);
    if (mask.size() != r.evidence->size()) {
      throw InputError(fmt::format("{}: mask {}x{} but the frames are {}x{} (--score-evidence)", it->second.path.string(),
                                   mask.cols, mask.rows, r.evidence->size().width, r.evidence->size().height));
    }
    const auto b = boxes_.find(r.frame);
    separation_.add(*r.evidence, mask, b == boxes_.end() ? std::span<const cv::Rect2d>{} : b->second);
  }
  [[nodiscard]] json to_json() const { return json::parse(evidence_separation_json(separation_.report())); }

 private:
  std::map<int, ObjectMaskFile> masks_;
  std::map<int, std::vector<cv::Rect2d>> boxes_;
  EvidenceSeparation separation_;
};

/// Latency (capture to written result) and drops of a live input, for the progress line and
/// summary.json.
struct LiveStats {
  std::vector<double> latency_ms;
  [[nodiscard]] std::string note(const SourceStats& s) const {
    return fmt::format("dropped {}  latency {:.0f} ms", s.dropped, latency_ms.empty() ? 0.0 : latency_ms.back());
  }
  [[nodiscard]] json to_json(const SourceStats& s) const {
    const SampleSummary l = summarize(latency_ms);
    return {{"captured", s.captured}, {"dropped", s.dropped},
            {"latency_ms", {{"mean", l.mean}, {"median", l.median}, {"max", l.max}}}};
  }
};

/// Runs one sequence (`spec`: its frames, or a live input); returns its summary (also written
/// to plan.summary).
json run_sequence(const TrackOptions& o, const Config& config, const std::string& spec, const DatasetSequence& seq,
                  const OutputPlan& plan, bool live) {
  const std::string& name = seq.name;
  // A calibrated rig (K, a stereo pair) runs at the size it was calibrated for: K and the
  // rectified baseline are in those pixels, so the working size does not apply to it
  // (--resize still does, and K of another size is then refused).
  const bool calibrated = !o.intrinsics.empty() || !o.right.empty();
  auto sequence_options = [&] {
    FrameSequenceOptions f = o.sequence.frame_options(config);
    if (calibrated) f.max_width = 0;
    return f;
  };
  FrameSequenceOptions frame_options = sequence_options();
  if (o.sequence.fps.empty()) frame_options.fps = seq.fps;  // --fps wins over seqinfo.ini
  // A rosbag (the ROS build) is read through ros/'s ImageSource under a FrameSequence.
  const std::unique_ptr<FrameSource> source =
      !live && (is_rosbag(spec) || !o.topic.empty())
          ? std::make_unique<FrameSequence>(open_frames(spec, o.topic, frame_options))
          : make_frame_source(spec, frame_options, live, o.timeout);
  FrameSource& frames = *source;
  frames.set_warning_handler([](const std::string& w) { spdlog::warn("{}", w); });
  if (!live && frames.size() < 2) {
    throw InputError(fmt::format("{}: needs at least two frames, found {}", spec, frames.size()));
  }
  // A second run on these folders fails here, before it writes anything.
  const OutputLock lock(plan);

  Tracker tracker(config, read_sensors(o, config));
  // The stereo path's right frames, read in step with the left ones.
  std::optional<FrameSequence> right_frames;
  if (tracker.stereo()) {
    const fs::path right(o.right);
    if (!fs::exists(right)) throw InputError(fmt::format("{}: no such file or folder (--right)", right.string()));
    right_frames.emplace(right, sequence_options());
    right_frames->set_warning_handler([](const std::string& w) { spdlog::warn("{}", w); });
    if (right_frames->size() != frames.size()) {
      throw InputError(fmt::format("{}: {} right frames, but {} has {} left frames", right.string(), right_frames->size(),
                                   spec, frames.size()));
    }
  }

  RenderConfig render_config = config.render;
  render_config.panels = render_config.panels || o.panels;
  TrackOutputs outputs(plan, render_config, frames.fps() > 0 ? frames.fps() : 10.0);
  std::optional<LiveView> view;
  if (o.show) view.emplace(name, render_config);

  std::optional<EvidenceScorer> scorer;
  if (!o.score_evidence.empty()) scorer.emplace(o.score_evidence);
  Progress progress(name, frames.size(), !global_options().quiet);
  const auto start = Clock::now();
  StageStats stats;
  LiveStats live_stats;
  int processed = 0, ego_failures = 0;
  std::map<std::string, int> evidence_models;  // frames per way the evidence was made (auto, fallbacks)
  cv::Size working_size;                       // of the processed frames (working_width, --resize)
  double fps_smoothed = 0.0;
  bool interrupted = false, quit = false;
  // Two frames in turn: the tracker keeps the previous one (shallow), the source fills the other.
  Frame buffers[2];
  for (int k = 0; frames.next(buffers[k]); k ^= 1) {
    const Frame* frame = &buffers[k];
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
    // Under --resize or the working size (working_width) the frames are scaled on purpose.
    if (processed == 0 && !seq.size.empty() && frames.to_input_scale() == cv::Point2d(1.0, 1.0) &&
        frame->size() != seq.size) {
      throw InputError(fmt::format("{}: frame size {}x{} differs from {}x{} of the sequence's seqinfo.ini",
                                   frame->source, frame->size().width, frame->size().height, seq.size.width,
                                   seq.size.height));
    }
    ++processed;
    working_size = frame->size();
    stats.add(r);
    if (!r.first && !r.ego.ok) ++ego_failures;
    if (r.evidence && !r.evidence->model.empty()) ++evidence_models[r.evidence->model];
    if (scorer) scorer->add(r);
    outputs.write(*frame, r, frames.to_input_scale(), fps_smoothed);
    if (view && !view->show(*frame, r, fps_smoothed)) quit = true;
    const double ms = ms_since(t_frame);
    const double fps_now = ms > 0 ? 1000.0 / ms : 0.0;
    fps_smoothed = fps_smoothed == 0.0 ? fps_now : 0.9 * fps_smoothed + 0.1 * fps_now;
    if (frames.live()) {
      live_stats.latency_ms.push_back(ms_since(frames.captured_at()));
      progress.update(processed, live_stats.note(frames.stats()));
    } else {
      progress.update(processed);
    }
    if (quit || StopRequest::requested()) {
      interrupted = !quit;
      spdlog::warn("{}: {} after frame {}; closing outputs", name, quit ? "quit" : "interrupted", r.frame);
      break;
    }
  }
  progress.finish();
  const double seconds = ms_since(start) / 1000.0;

  json summary{{"sequence", name},
               {"input", spec},
               {"layout", to_string(seq.layout)},
               {"frames", processed},
               {"seconds", seconds},
               {"fps", seconds > 0 ? processed / seconds : 0.0},
               {"stages", stats.to_json()},
               {"evidence", tracker.stereo() ? kStereoEvidence : to_string(config.evidence.kind)},
               {"evidence_frames", evidence_models},
               {"working_size", {working_size.width, working_size.height}},
               // What the keys that scale with the working width were multiplied by.
               {"pixel_scale", pixel_scale(config, working_size.width)},
               {"ego_failures", ego_failures},
               {"tracks", outputs.confirmed_tracks()},
               {"interrupted", interrupted}};
  if (scorer) summary["evidence_separation"] = scorer->to_json();
  if (frames.live()) {
    summary["live"] = live_stats.to_json(frames.stats());
    summary["dropped"] = frames.stats().dropped;
  }
  if (interrupted) {
    // Partial outputs keep their part names (the summary too: summary.json.part), so no
    // complete output of an earlier run is replaced.
    summary["outputs"] = outputs.close(false);
    summary["config"] = config_to_json(config);
    if (!plan.summary.empty()) {
      AtomicFile out(plan.summary);  // not committed: stays "summary.json.part"
      out.stream() << summary.dump(2) << '\n';
      out.flush();
    }
    return summary;
  }
  const SignalsHeld held;  // all outputs are renamed into place, or none
  summary["outputs"] = outputs.close(true);
  summary["config"] = config_to_json(config);
  if (!plan.summary.empty()) {
    AtomicFile out(plan.summary);
    out.stream() << summary.dump(2) << '\n';
    out.commit();
  }
  return summary;
}

/// The sequences to run: the live input, the one sequence, or the shard's share of a dataset
/// root's sequences (any layout).
std::vector<DatasetSequence> choose_sequences(const TrackOptions& o, const std::string& spec, bool live,
                                              bool& dataset) {
  const Shard shard = o.shard.empty() ? Shard{} : parse_shard(o.shard);
  dataset = false;
  if (live) {
    if (!o.shard.empty()) throw ConfigError("--shard takes a dataset root, not a live input");
    DatasetSequence s;
    s.name = live_input_kind(spec).empty() ? sequence_name(spec) : fmt::format("{}{}", live_input_kind(spec),
                                                                               live_input_kind(spec) == "camera" ? spec : "");
    s.frames = spec;
    return {s};
  }
  const fs::path input(spec);
  if (!fs::exists(input)) throw InputError(fmt::format("{}: no such file or folder", input.string()));
  DatasetInput d = resolve_dataset(input);
  dataset = d.root;
  if (!o.shard.empty() && !dataset)
    throw ConfigError(fmt::format("--shard takes a dataset root; {} is one sequence", input.string()));
  return select_shard(d.sequences, shard);
}

void run_track(const TrackOptions& o) {
  StopRequest::install();
  Config app_config = o.overrides.apply();
  const bool with_stereo = stereo_requested(o, app_config);
  if (o.camera.empty() == o.input.empty()) throw ConfigError("track: give INPUT or --camera, not both");
  const std::string spec = o.camera.empty() ? o.input : o.camera;
  if (!o.camera.empty() && live_input_kind(o.camera) != "camera" && live_input_kind(o.camera) != "device")
    throw ConfigError(fmt::format("--camera ({}) must be a camera index (0) or a device (/dev/video0)", o.camera));
  const bool live = o.live || !live_input_kind(spec).empty();
  if (with_stereo) {
    if (live) throw ConfigError("--right takes a recorded sequence, not a live input");
    (void)read_stereo_calib(o.stereo_calib);  // a missing or unparsable file fails before any output
    if (!fs::exists(o.right)) throw InputError(fmt::format("{}: no such file or folder (--right)", o.right));
  }
  if (o.show) check_display();

  bool dataset = false;
  const std::vector<DatasetSequence> sequences = choose_sequences(o, spec, live, dataset);
  if (dataset && with_stereo) throw ConfigError("--right takes one sequence, not a dataset root");

  // Every plan is checked before the first sequence runs: clashing outputs fail at once.
  std::vector<OutputPlan> plans;
  for (const auto& seq : sequences) {
    plans.push_back(plan_outputs(o, spec, dataset, seq.name));
    check_output_plan(plans.back(), {{"INPUT", live ? fs::path() : seq.frames},
                                     {"--right", o.right},
                                     {"--imu", o.imu},
                                     {"--intrinsics", o.intrinsics},
                                     {"--stereo-calib", o.stereo_calib}});
  }

  json combined = json::array();
  for (std::size_t i = 0; i < sequences.size(); ++i) {
    const DatasetSequence& seq = sequences[i];
    const OutputPlan& plan = plans[i];
    const json s = run_sequence(o, app_config, live ? spec : seq.frames.string(), seq, plan, live);
    combined.push_back(s);
    fmt::print("{}: {} frames in {:.1f} s ({:.1f} frames/s), {} tracks{}{}{}\n", seq.name, s["frames"].get<int>(),
               s["seconds"].get<double>(), s["fps"].get<double>(), s["tracks"].get<std::size_t>(),
               s.contains("dropped") ? fmt::format(", {} dropped", s["dropped"].get<long long>()) : "",
               plan.dir.empty() ? "" : " -> " + plan.dir.string(), s["interrupted"].get<bool>() ? " (interrupted)" : "");
    if (StopRequest::requested()) break;
  }
  if (dataset) {
    const fs::path root = o.out_dir.empty() ? fs::path("out") : fs::path(o.out_dir);
    fs::create_directories(root);
    json summary = combine_summaries(spec, combined);
    summary["interrupted"] = summary["interrupted"].get<bool>() || StopRequest::requested();
    // Each shard writes its own summary, so shards sharing -o never overwrite each other's.
    const Shard shard = o.shard.empty() ? Shard{} : parse_shard(o.shard);
    const fs::path file =
        root / (shard.sharded() ? fmt::format("summary.shard-{}-of-{}.json", shard.index, shard.count) : "summary.json");
    AtomicFile out(file);
    out.stream() << summary.dump(2) << '\n';
    if (StopRequest::requested()) {
      out.flush();  // stays "<name>.part"
    } else {
      out.commit();
      fmt::print("{} sequences, {} frames, {:.1f} frames/s -> {}\n", combined.size(), summary["frames"].get<long long>(),
                 summary["fps"].get<double>(), file.string());
    }
  }
  if (StopRequest::requested()) throw interrupted_error();
}

void setup(CLI::App& app) {
  auto o = std::make_shared<TrackOptions>();
  auto* cmd = app.add_subcommand("track", "Track independently moving objects in a sequence, a video or a dataset root");
  cmd->add_option("INPUT", o->input,
                  "Folder of frames, video file, dataset root (plain, MOTChallenge, KITTI, DAVIS, PARSE-27k), camera "
                  "index, /dev/videoN, RTSP/HTTP URL or GStreamer pipeline");
  cmd->add_option("--camera", o->camera, "Read a live camera: an index (0) or a device (/dev/video0)");
  cmd->add_option("--topic", o->topic,
                  "INPUT is a rosbag: read this sensor_msgs/Image topic, with its time stamps (ROS build only)");
  cmd->add_flag("--live", o->live,
                "Play a video file through the live path at its frame rate (a stand-in camera: frames that arrive "
                "while one is processed are dropped)");
  cmd->add_flag("--show", o->show, "Open a window with the overlay (space pauses, q quits and writes the outputs)");
  cmd->add_option("--timeout", o->timeout, "Longest wait for a live input to open or send a frame, seconds")
      ->capture_default_str();
  cmd->add_option("--shard", o->shard,
                  "Run the I-th (0-based) of N equal shares of a dataset root's sequences, e.g. "
                  "$SLURM_ARRAY_TASK_ID/$SLURM_ARRAY_TASK_COUNT");
  cmd->add_option("-o,--output", o->out_dir,
                  "Output folder (default out/<input name>/; for a dataset root, DIR/<sequence>/)");
  cmd->add_option("--ego", o->ego, "Write the ego-motion CSV here");
  cmd->add_option("--tracks", o->tracks, "Write confirmed tracks (MOTChallenge) here");
  cmd->add_option("--json", o->jsonl, "Write one JSON object per frame (tracks, clusters) here");
  cmd->add_option("--video", o->video, "Write the overlay video here (.mp4 H.264, or .avi MJPG)");
  cmd->add_flag("--no-video", o->no_video, "Do not render the overlay video");
  cmd->add_flag("--panels", o->panels, "Render uncompensated difference | compensated difference | particles");
  cmd->add_option("--frames-dir", o->frames_dir, "Also write the rendered frames as PNG into this folder");
  cmd->add_option("--imu", o->imu, "IMU log (frame,qw,qx,qy,qz,tx,ty,tz) for --estimator epipolar; needs --intrinsics");
  cmd->add_option("--intrinsics", o->intrinsics, "Camera intrinsics K (OpenCV YAML) for --estimator epipolar: the essential matrix instead of F");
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
  cmd->add_option("--particles-out", o->particles_out,
                  "Write every frame's particles (frame,x,y,weight in the input's pixels) here, for eval --particles");
  cmd->add_option("--score-evidence", o->score_evidence,
                  "Score each frame's motion evidence against the object masks in this folder (a synth scene, or "
                  "masks/, DAVIS Annotations/; boxes from its gt.txt): evidence_separation in summary.json");
  add_sequence_options(*cmd, o->sequence);
  add_tracker_options(*cmd, o->overrides);
  cmd->callback([o] { with_logging([&] { run_track(*o); }); });
}

const bool registered = register_command(10, setup);

}  // namespace
}  // namespace egotrack::cli
