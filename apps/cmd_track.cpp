// egotrack track: run the tracker over a sequence (or a dataset root of sequences) and write
// the overlay video, tracks (MOTChallenge and JSON lines), the ego-motion CSV and a summary.
#include <chrono>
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
#include "config_file.hpp"
#include "egotrack/registration/epipolar.hpp"
#include "egotrack/core/error.hpp"
#include "egotrack/core/timing.hpp"
#include "egotrack/io/frame_sequence.hpp"
#include "egotrack/io/atomic_file.hpp"
#include "egotrack/io/calibration.hpp"
#include "egotrack/io/ego_csv.hpp"
#include "egotrack/io/imu_log.hpp"
#include "egotrack/io/mot.hpp"
#include "egotrack/video/render.hpp"
#include "egotrack/stereo/pipeline.hpp"
#include "egotrack/tracker.hpp"
#include "egotrack/video/video_writer.hpp"
#include "progress.hpp"
#include "run_control.hpp"

namespace egotrack::cli {
namespace {

namespace fs = std::filesystem;
using json = nlohmann::json;

struct TrackOptions {
  std::string input;
  std::string out_dir;             // -o: the output folder (single input) or root (dataset)
  std::string ego, tracks, jsonl;  // explicit single files
  std::string video, frames_dir;
  std::string imu, intrinsics;  // for --estimator epipolar
  std::string right, stereo_calib;       // Min & Huang's stereo residual flow
  std::string evidence;                  // residual-flow | difference (default: by --right)
  std::string stereo_boxes, stereo_motion;
  bool panels = false;
  bool no_video = false;
  bool strict = false;
  SequenceOptions sequence;
  TrackerOverrides overrides;
  RenderConfig render;
};

/// Where one sequence's outputs go; empty paths are not written.
struct OutputPlan {
  fs::path dir;  // empty when only explicit files are written
  fs::path ego, tracks, jsonl, video, frames_dir, summary;
  fs::path stereo_boxes, stereo_motion;  // stereo path only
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

/// A track with its positions carried back to the input's pixels (--resize).
Track to_input(Track t, cv::Point2d scale) {
  t.box = scale_box(t.box, scale);
  t.centre = {t.centre.x * scale.x, t.centre.y * scale.y};
  t.velocity = {t.velocity.x * scale.x, t.velocity.y * scale.y};
  return t;
}

json track_json(const Track& t) {
  return {{"id", t.id},
          {"state", t.state == TrackState::Confirmed ? "confirmed" : t.state == TrackState::Ended ? "ended" : "tentative"},
          {"box", {t.box.x, t.box.y, t.box.width, t.box.height}},
          {"centre", {t.centre.x, t.centre.y}},
          {"velocity", {t.velocity.x, t.velocity.y}},
          {"confidence", t.confidence},
          {"age", t.age},
          {"hits", t.hits}};
}

json cluster_json(const Cluster& c, cv::Point2d s) {
  const cv::Rect2d box = scale_box(c.box, s);
  return {{"particles", c.num_particles},
          {"mass", c.mass},
          {"mean", {c.mean.x * s.x, c.mean.y * s.y}},
          {"covariance", {c.covariance(0, 0) * s.x * s.x, c.covariance(0, 1) * s.x * s.y, c.covariance(1, 1) * s.y * s.y}},
          {"velocity", {c.velocity.x * s.x, c.velocity.y * s.y}},
          {"box", {box.x, box.y, box.width, box.height}},
          {"evidence", c.evidence}};
}

/// Running means of the per-stage times (and of the stereo stages, when they run).
struct StageStats {
  StageTimes sum;
  StereoTimes stereo;
  bool with_stereo = false;
  int frames = 0;
  void add(const StageTimes& t) {
    sum.ego += t.ego;
    sum.compensation += t.compensation;
    sum.filter += t.filter;
    sum.clusters += t.clusters;
    sum.tracks += t.tracks;
    ++frames;
  }
  void add(const StereoTimes& t) {
    with_stereo = true;
    stereo.disparity += t.disparity;
    stereo.flow += t.flow;
    stereo.odometry += t.odometry;
    stereo.residual += t.residual;
    stereo.segmentation += t.segmentation;
  }
  [[nodiscard]] json to_json() const {
    auto stage = [&](double total_ms) {
      const double ms = frames ? total_ms / frames : 0.0;
      return json{{"ms", ms}, {"fps", ms > 0 ? 1000.0 / ms : 0.0}};
    };
    json out{{"ego_motion", stage(sum.ego)},     {"compensation", stage(sum.compensation)},
             {"particle_filter", stage(sum.filter)}, {"clusters", stage(sum.clusters)},
             {"tracks", stage(sum.tracks)},      {"pipeline", stage(sum.total() + stereo.total())}};
    if (with_stereo) {
      // The stereo path replaces ego_motion and compensation (both 0 then).
      out["stereo_disparity"] = stage(stereo.disparity);
      out["stereo_flow"] = stage(stereo.flow);
      out["stereo_odometry"] = stage(stereo.odometry);
      out["stereo_residual"] = stage(stereo.residual);
      out["stereo_segmentation"] = stage(stereo.segmentation);
    }
    return out;
  }
};

/// Whether the residual-flow evidence runs, from --evidence and --right / --stereo-calib.
bool stereo_requested(const TrackOptions& o) {
  if (!o.evidence.empty() && o.evidence != "residual-flow" && o.evidence != "difference") {
    throw ConfigError(fmt::format("--evidence '{}' must be residual-flow or difference", o.evidence));
  }
  const bool stereo_inputs = !o.right.empty() || !o.stereo_calib.empty();
  if (o.evidence == "difference" && stereo_inputs) {
    throw ConfigError("--right and --stereo-calib need --evidence residual-flow (difference is the mono path)");
  }
  if (!stereo_inputs && o.evidence != "residual-flow") return false;
  if (o.right.empty() || o.stereo_calib.empty()) {
    throw ConfigError("--evidence residual-flow needs --right RIGHT and --stereo-calib FILE together");
  }
  return true;
}

/// The tracker; with --imu / --intrinsics, around the epipolar estimator with that prior.
Tracker make_tracker(const TrackOptions& o, const TrackerConfig& config) {
  if (o.imu.empty() && o.intrinsics.empty()) return Tracker(config);
  if (o.imu.empty() || o.intrinsics.empty()) throw ConfigError("--imu and --intrinsics go together");
  if (config.ego.kind != EstimatorKind::Epipolar) throw ConfigError("--imu needs --estimator epipolar");
  return Tracker(config, make_epipolar_estimator(config.ego, read_intrinsics(o.intrinsics), read_imu_csv(o.imu)));
}

/// Runs one sequence; returns its summary (also written to plan.summary).
json run_sequence(const TrackOptions& o, const AppConfig& app_config, const fs::path& input, const OutputPlan& plan,
                  const std::string& name) {
  const TrackerConfig& config = app_config;
  FrameSequence frames(input, o.sequence.frame_options(o.strict));
  frames.set_warning_handler([](const std::string& w) { spdlog::warn("{}", w); });
  if (frames.size() < 2) {
    throw InputError(fmt::format("{}: needs at least two frames, found {}", input.string(), frames.size()));
  }
  if (!plan.dir.empty()) fs::create_directories(plan.dir);

  Tracker tracker = make_tracker(o, config);
  // Min & Huang's stereo residual flow: right frames read in step with the left ones.
  std::optional<StereoPipeline> stereo;
  std::optional<FrameSequence> right_frames;
  std::optional<MotWriter> boxes_out;
  std::optional<AtomicFile> motion_out;
  if (!o.right.empty()) {
    const StereoCalib calib = read_stereo_calib(o.stereo_calib);
    const fs::path right(o.right);
    if (!fs::exists(right)) throw InputError(fmt::format("{}: no such file or folder (--right)", right.string()));
    right_frames.emplace(right, o.sequence.frame_options(o.strict));
    right_frames->set_warning_handler([](const std::string& w) { spdlog::warn("{}", w); });
    if (right_frames->size() != frames.size()) {
      throw InputError(fmt::format("{}: {} right frames, but {} has {} left frames", right.string(), right_frames->size(),
                                   input.string(), frames.size()));
    }
    stereo.emplace(app_config.stereo, calib);
    if (!plan.stereo_boxes.empty()) boxes_out.emplace(plan.stereo_boxes);
    if (!plan.stereo_motion.empty()) {
      motion_out.emplace(plan.stereo_motion);
      motion_out->stream() << "frame,ok,vx,vy,vz,wx,wy,wz,corners,points,inliers,rms\n";
    }
  }
  std::optional<EgoCsvWriter> ego_out;
  std::optional<MotWriter> tracks_out;
  std::optional<AtomicFile> jsonl_out;
  if (!plan.ego.empty()) ego_out.emplace(plan.ego);
  if (!plan.tracks.empty()) tracks_out.emplace(plan.tracks);
  if (!plan.jsonl.empty()) jsonl_out.emplace(plan.jsonl);

  RenderConfig render_config = app_config.render;
  render_config.panels = render_config.panels || o.panels;
  const bool rendering = !plan.video.empty() || !plan.frames_dir.empty();
  std::optional<Renderer> renderer;
  std::unique_ptr<VideoSink> video;
  std::unique_ptr<PngSink> pngs;
  if (rendering) renderer.emplace(render_config);

  Progress progress(name, frames.size(), !global_options().quiet);
  const auto start = std::chrono::steady_clock::now();
  StageStats stats;
  int processed = 0, ego_failures = 0;
  std::vector<int> confirmed_ids;
  double fps_smoothed = 0.0;
  bool interrupted = false;

  TrackerResult first_stereo;  // the stereo path's first frame: disparity only
  while (auto frame = frames.next()) {
    const auto t_frame = Clock::now();
    const TrackerResult* result = nullptr;
    if (stereo) {
      auto right_frame = right_frames->next();
      if (!right_frame) {
        throw InputError(fmt::format("{}: no right frame for left frame {} ({})", o.right, frame->index, frame->source));
      }
      const StereoResult& s = stereo->process(*frame, *right_frame);
      if (s.first) {
        first_stereo.frame = frame->index;
        result = &first_stereo;
      } else {
        result = &tracker.process(*frame, s.ego, *s.evidence);
        stats.add(s.times);
        if (boxes_out) {
          for (const auto& b : s.boxes) boxes_out->write(BoxRecord{frame->index, -1, b, 1.0, -1});
          boxes_out->flush();
        }
        if (motion_out) {
          const auto& m = s.motion;
          motion_out->stream() << fmt::format("{},{},{:.9g},{:.9g},{:.9g},{:.9g},{:.9g},{:.9g},{},{},{},{:.4f}\n",
                                              frame->index, m.ok ? 1 : 0, m.V[0], m.V[1], m.V[2], m.W[0], m.W[1],
                                              m.W[2], m.corners, m.points, m.inliers, m.rms);
          motion_out->flush();
        }
      }
    } else {
      result = &tracker.process(*frame);
    }
    const TrackerResult& r = *result;
    ++processed;
    if (!r.first) {
      stats.add(r.times);
      if (!r.ego.ok) ++ego_failures;
      if (ego_out) ego_out->write(r.frame, r.ego);
    }
    json line{{"frame", r.frame}};
    if (!r.first) {
      line["ego"] = {{"ok", r.ego.ok}, {"model", to_string(r.ego.warp.model)}, {"inliers", r.ego.inliers},
                     {"rms", r.ego.rms}};
    }
    line["particles"] = r.particles.size();
    line["tracks"] = json::array();
    // Tracks and clusters are written in the input's pixels, whatever --resize processed.
    const cv::Point2d scale = frames.to_input_scale();
    for (const Track& processed_track : r.tracks) {
      if (processed_track.state != TrackState::Confirmed) continue;
      const Track t = to_input(processed_track, scale);
      if (tracks_out) tracks_out->write(BoxRecord{r.frame, t.id, t.box, t.confidence, -1});
      line["tracks"].push_back(track_json(t));
      if (std::find(confirmed_ids.begin(), confirmed_ids.end(), t.id) == confirmed_ids.end()) confirmed_ids.push_back(t.id);
    }
    line["clusters"] = json::array();
    for (const Cluster& c : r.clusters) line["clusters"].push_back(cluster_json(c, scale));
    if (jsonl_out) jsonl_out->stream() << line.dump() << '\n';
    // Flushed per frame, so an interrupted run keeps every frame it finished.
    if (tracks_out) tracks_out->flush();
    if (jsonl_out) jsonl_out->flush();
    if (ego_out) ego_out->flush();

    if (renderer) {
      RenderInput in{*frame};
      in.evidence = r.evidence;
      in.particles = r.particles;
      in.clusters = r.clusters;
      in.tracks = r.tracks;
      in.fps = fps_smoothed;
      in.ego = r.first ? nullptr : &r.ego;
      const cv::Mat& image = renderer->render(in);
      if (!plan.video.empty() && !video) {
        video = std::make_unique<VideoSink>(plan.video, image.size(), frames.fps() > 0 ? frames.fps() : 10.0);
      }
      if (!plan.frames_dir.empty() && !pngs) pngs = std::make_unique<PngSink>(plan.frames_dir);
      if (video) video->write(image);
      if (pngs) pngs->write(image);
    }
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
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();

  json outputs = json::object();
  if (ego_out) { ego_out->close(); outputs["ego"] = plan.ego.string(); }
  if (tracks_out) { tracks_out->close(); outputs["tracks"] = plan.tracks.string(); }
  if (jsonl_out) { jsonl_out->commit(); outputs["jsonl"] = plan.jsonl.string(); }
  if (video) { video->close(); outputs["video"] = video->path().string(); }
  if (pngs) { pngs->close(); outputs["frames_dir"] = plan.frames_dir.string(); }
  if (boxes_out) { boxes_out->close(); outputs["stereo_boxes"] = plan.stereo_boxes.string(); }
  if (motion_out) { motion_out->commit(); outputs["stereo_motion"] = plan.stereo_motion.string(); }

  json summary{{"sequence", name},
               {"input", input.string()},
               {"frames", processed},
               {"seconds", seconds},
               {"fps", seconds > 0 ? processed / seconds : 0.0},
               {"stages", stats.to_json()},
               {"evidence", stereo ? "residual-flow" : "difference"},
               {"ego_failures", ego_failures},
               {"tracks", confirmed_ids.size()},
               {"interrupted", interrupted},
               {"outputs", outputs},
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
  const AppConfig app_config = o.overrides.apply_app();
  const bool with_stereo = stereo_requested(o);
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
  cmd->add_option("-o,--output", o->out_dir,
                  "Output folder (default out/<input name>/; for a dataset root, DIR/<sequence>/)");
  cmd->add_option("--ego", o->ego, "Write the ego-motion CSV here");
  cmd->add_option("--tracks", o->tracks, "Write confirmed tracks (MOTChallenge) here");
  cmd->add_option("--json", o->jsonl, "Write one JSON object per frame (tracks, clusters) here");
  cmd->add_option("--video", o->video, "Write the overlay video here (.mp4 H.264, or .avi MJPG)");
  cmd->add_flag("--no-video", o->no_video, "Do not render the overlay video");
  cmd->add_flag("--panels", o->panels, "Render uncompensated difference | compensated difference | particles");
  cmd->add_option("--frames-dir", o->frames_dir, "Also write the rendered frames as PNG into this folder");
  cmd->add_flag("--strict", o->strict, "An unreadable frame is an error (default: skipped with a warning)");
  cmd->add_option("--imu", o->imu, "IMU log (frame,qw,qx,qy,qz,tx,ty,tz) for --estimator epipolar");
  cmd->add_option("--intrinsics", o->intrinsics, "Camera intrinsics K (OpenCV YAML) for --estimator epipolar");
  cmd->add_option("--right", o->right,
                  "Right camera's frames (folder or video, rectified) for Min & Huang's stereo residual flow");
  cmd->add_option("--stereo-calib", o->stereo_calib, "Stereo calibration (OpenCV YAML: K, baseline in metres)");
  cmd->add_option("--evidence", o->evidence,
                  "Motion evidence: residual-flow (stereo, default with --right) or difference (mono, default)");
  cmd->add_option("--stereo-boxes", o->stereo_boxes,
                  "Write Min & Huang's residual-flow boxes (MOTChallenge, id -1) here");
  cmd->add_option("--stereo-motion", o->stereo_motion, "Write the stereo odometry (frame,ok,V,W,...) CSV here");
  add_sequence_options(*cmd, o->sequence);
  add_tracker_options(*cmd, o->overrides);
  cmd->callback([o] {
    setup_logging(global_options().verbosity, global_options().quiet);
    run_track(*o);
  });
}

const bool registered = register_command(10, setup);

}  // namespace
}  // namespace egotrack::cli
