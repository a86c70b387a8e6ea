#include "track_outputs.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <system_error>

#include <fmt/format.h>

#include "egotrack/core/error.hpp"

namespace egotrack::cli {
using json = nlohmann::json;
namespace fs = std::filesystem;
namespace {

/// A track with its positions carried back to the input's pixels (--resize).
Track to_input_pixels(Track t, cv::Point2d scale) {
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

}  // namespace

void StageStats::add(const TrackerResult& r) {
  if (r.first) return;
  sum_.ego += r.times.ego;
  sum_.compensation += r.times.compensation;
  sum_.filter += r.times.filter;
  sum_.clusters += r.times.clusters;
  sum_.tracks += r.times.tracks;
  ++frames_;
  if (r.stereo != nullptr) {
    with_stereo_ = true;
    const StereoTimes& t = r.stereo->times;
    stereo_.disparity += t.disparity;
    stereo_.flow += t.flow;
    stereo_.odometry += t.odometry;
    stereo_.residual += t.residual;
    stereo_.segmentation += t.segmentation;
  }
}

json StageStats::to_json() const {
  auto stage = [&](double total_ms) {
    const double ms = frames_ ? total_ms / frames_ : 0.0;
    return json{{"ms", ms}, {"fps", ms > 0 ? 1000.0 / ms : 0.0}};
  };
  json out{{"ego_motion", stage(sum_.ego)},     {"compensation", stage(sum_.compensation)},
           {"particle_filter", stage(sum_.filter)}, {"clusters", stage(sum_.clusters)},
           {"tracks", stage(sum_.tracks)},      {"pipeline", stage(sum_.total() + stereo_.total())}};
  if (with_stereo_) {
    // The stereo path replaces ego_motion and compensation (both 0 then).
    out["stereo_disparity"] = stage(stereo_.disparity);
    out["stereo_flow"] = stage(stereo_.flow);
    out["stereo_odometry"] = stage(stereo_.odometry);
    out["stereo_residual"] = stage(stereo_.residual);
    out["stereo_segmentation"] = stage(stereo_.segmentation);
  }
  return out;
}

TrackOutputs::TrackOutputs(const OutputPlan& plan, const RenderConfig& render, double fps)
    : plan_(plan), fps_(fps) {
  if (!plan_.ego.empty()) ego_.emplace(plan_.ego);
  if (!plan_.tracks.empty()) tracks_.emplace(plan_.tracks);
  if (!plan_.jsonl.empty()) jsonl_.emplace(plan_.jsonl);
  if (!plan_.stereo_boxes.empty()) stereo_boxes_.emplace(plan_.stereo_boxes);
  if (!plan_.stereo_motion.empty()) {
    stereo_motion_.emplace(plan_.stereo_motion);
    stereo_motion_->stream() << "frame,ok,vx,vy,vz,wx,wy,wz,corners,points,inliers,rms\n";
  }
  if (!plan_.video.empty() || !plan_.frames_dir.empty()) renderer_.emplace(render);
}

TrackOutputs::~TrackOutputs() = default;

void TrackOutputs::write(const Frame& frame, const TrackerResult& r, cv::Point2d to_input, double fps_now) {
  if (!r.first) {
    if (ego_) ego_->write(r.frame, r.ego);
    if (r.stereo != nullptr && stereo_boxes_) {
      for (const auto& b : r.stereo->boxes) stereo_boxes_->write(BoxRecord{r.frame, -1, b, 1.0, -1});
      stereo_boxes_->flush();
    }
    if (r.stereo != nullptr && stereo_motion_) {
      const auto& m = r.stereo->motion;
      stereo_motion_->stream() << fmt::format("{},{},{:.9g},{:.9g},{:.9g},{:.9g},{:.9g},{:.9g},{},{},{},{:.4f}\n",
                                              r.frame, m.ok ? 1 : 0, m.V[0], m.V[1], m.V[2], m.W[0], m.W[1], m.W[2],
                                              m.corners, m.points, m.inliers, m.rms);
      stereo_motion_->flush();
    }
  }
  if (!plan_.particles.empty()) {
    if (!particles_) {
      // The header names the input's size: the particles are written in its pixels.
      const cv::Size input(static_cast<int>(std::lround(frame.size().width * to_input.x)),
                           static_cast<int>(std::lround(frame.size().height * to_input.y)));
      particles_.emplace(plan_.particles, input);
    }
    particles_->write(r.frame, r.particles, to_input);
    particles_->flush();
  }
  json line{{"frame", r.frame}, {"time", frame.timestamp}};
  if (!r.first) {
    line["ego"] = {{"ok", r.ego.ok}, {"model", to_string(r.ego.warp.model)}, {"inliers", r.ego.inliers}, {"rms", r.ego.rms}};
  }
  line["particles"] = r.particles.size();
  line["tracks"] = json::array();
  // Tracks and clusters are written in the input's pixels, whatever --resize processed.
  for (const Track& processed_track : r.tracks) {
    if (processed_track.state != TrackState::Confirmed) continue;
    const Track t = to_input_pixels(processed_track, to_input);
    if (tracks_) tracks_->write(BoxRecord{r.frame, t.id, t.box, t.confidence, -1});
    line["tracks"].push_back(track_json(t));
    if (std::find(confirmed_ids_.begin(), confirmed_ids_.end(), t.id) == confirmed_ids_.end()) {
      confirmed_ids_.push_back(t.id);
    }
  }
  // tracks.backfill: rows of earlier frames for the tracks confirmed now (tracks.txt only).
  if (tracks_) {
    for (const BoxRecord& b : r.backfill) tracks_->write(BoxRecord{b.frame, b.id, scale_box(b.box, to_input), b.confidence, -1});
  }
  line["clusters"] = json::array();
  for (const Cluster& c : r.clusters) line["clusters"].push_back(cluster_json(c, to_input));
  if (jsonl_) jsonl_->stream() << line.dump() << '\n';
  // Flushed per frame, so an interrupted run keeps every frame it finished.
  if (tracks_) tracks_->flush();
  if (jsonl_) jsonl_->flush();
  if (ego_) ego_->flush();

  if (renderer_) {
    RenderInput in{frame};
    in.evidence = r.evidence;
    in.particles = r.particles;
    in.clusters = r.clusters;
    in.tracks = r.tracks;
    in.fps = fps_now;
    in.ego = r.first ? nullptr : &r.ego;
    const cv::Mat& image = renderer_->render(in);
    if (!plan_.video.empty() && !video_) video_ = std::make_unique<VideoSink>(plan_.video, image.size(), fps_);
    if (!plan_.frames_dir.empty() && !pngs_) pngs_ = std::make_unique<PngSink>(plan_.frames_dir);
    if (video_) video_->write(image);
    if (pngs_) pngs_->write(image);
  }
}

json TrackOutputs::close(bool complete) {
  json outputs = json::object();
  if (!complete) {
    // Everything stays under its part name; the destructors close the files (the video's
    // container index included, so the partial video plays).
    if (ego_) { ego_->flush(); outputs["ego"] = plan_.ego.string() + ".part"; }
    if (tracks_) { tracks_->flush(); outputs["tracks"] = plan_.tracks.string() + ".part"; }
    if (jsonl_) { jsonl_->flush(); outputs["jsonl"] = jsonl_->part_path().string(); }
    if (video_) outputs["video"] = video_->part_path().string();
    if (pngs_) outputs["frames_dir"] = plan_.frames_dir.string();
    if (stereo_boxes_) { stereo_boxes_->flush(); outputs["stereo_boxes"] = plan_.stereo_boxes.string() + ".part"; }
    if (stereo_motion_) { stereo_motion_->flush(); outputs["stereo_motion"] = stereo_motion_->part_path().string(); }
    if (particles_) { particles_->flush(); outputs["particles"] = particles_->part_path().string(); }
    return outputs;
  }
  // First make sure every file is whole (each flush throws on a failed write, the video is
  // read back), then rename them all, so a failure replaces no earlier output.
  if (ego_) ego_->flush();
  if (tracks_) tracks_->flush();
  if (jsonl_) jsonl_->flush();
  if (stereo_boxes_) stereo_boxes_->flush();
  if (stereo_motion_) stereo_motion_->flush();
  if (particles_) particles_->flush();
  if (video_) video_->finish();
  if (ego_) { ego_->close(); outputs["ego"] = plan_.ego.string(); }
  if (tracks_) { tracks_->close(); outputs["tracks"] = plan_.tracks.string(); }
  if (jsonl_) { jsonl_->commit(); outputs["jsonl"] = plan_.jsonl.string(); }
  if (video_) { video_->close(); outputs["video"] = video_->path().string(); }
  if (pngs_) { pngs_->close(); outputs["frames_dir"] = plan_.frames_dir.string(); }
  if (stereo_boxes_) { stereo_boxes_->close(); outputs["stereo_boxes"] = plan_.stereo_boxes.string(); }
  if (stereo_motion_) { stereo_motion_->commit(); outputs["stereo_motion"] = plan_.stereo_motion.string(); }
  if (particles_) { particles_->close(); outputs["particles"] = plan_.particles.string(); }
  return outputs;
}

namespace {

/// A path as the file system resolves it, for comparing (symlinks and ".." resolved as far as
/// the path exists).
fs::path resolved(const fs::path& p) {
  std::error_code ec;
  auto r = fs::weakly_canonical(fs::absolute(p, ec), ec);
  return ec ? fs::absolute(p) : r;
}

}  // namespace

void check_output_paths(const std::vector<NamedOutput>& files, const fs::path& frames_dir,
                        const std::vector<NamedInput>& inputs) {
  std::vector<std::pair<std::string, fs::path>> seen;
  for (const auto& [what, path] : files) {
    if (path.empty()) continue;
    const fs::path r = resolved(path);
    std::error_code ec;
    if (fs::is_directory(r, ec)) {
      throw ConfigError(fmt::format("{} would be written to {}, which is a folder; give a file name", what, path.string()));
    }
    for (const auto& [other, other_path] : seen) {
      if (other_path == r) throw ConfigError(fmt::format("{} and {} are both {}", other, what, path.string()));
    }
    for (const auto& in : inputs) {
      if (in.path.empty()) continue;
      const fs::path input = resolved(in.path);
      if (input == r) throw ConfigError(fmt::format("{} would overwrite the input {} ({})", what, in.what, path.string()));
      // A frame of an input folder (at any depth: MOT keeps them in img1/) is input too.
      const bool inside = std::mismatch(input.begin(), input.end(), r.begin(), r.end()).first == input.end();
      if (inside && fs::is_directory(input, ec) && fs::exists(r, ec) &&
          FrameSequence::has_image_extension(r)) {
        throw ConfigError(fmt::format("{} would overwrite a frame of the input {} ({})", what, in.what, path.string()));
      }
    }
    seen.emplace_back(what, r);
  }
  if (!frames_dir.empty()) {
    const fs::path r = resolved(frames_dir);
    for (const auto& in : inputs) {
      if (!in.path.empty() && resolved(in.path) == r) {
        throw ConfigError(fmt::format("--frames-dir {} is the input {}: its frames would be overwritten",
                                      frames_dir.string(), in.what));
      }
    }
    for (const auto& [what, path] : seen) {
      if (path == r) throw ConfigError(fmt::format("--frames-dir {} is also the {}", frames_dir.string(), what));
    }
  }
}

void check_output_plan(const OutputPlan& plan, const std::vector<NamedInput>& inputs) {
  check_output_paths({{"ego.csv (--ego)", plan.ego},
                      {"tracks (--tracks)", plan.tracks},
                      {"JSON lines (--json)", plan.jsonl},
                      {"video (--video)", plan.video},
                      {"summary.json", plan.summary},
                      {"stereo boxes (--stereo-boxes)", plan.stereo_boxes},
                      {"stereo motion (--stereo-motion)", plan.stereo_motion},
                      {"particles (--particles-out)", plan.particles}},
                     plan.frames_dir, inputs);
}

OutputLock::OutputLock(const OutputPlan& plan) {
  std::vector<fs::path> dirs;
  auto add = [&](const fs::path& folder) {
    const fs::path d = resolved(folder.empty() ? fs::path(".") : folder);
    if (std::find(dirs.begin(), dirs.end(), d) == dirs.end()) dirs.push_back(d);
  };
  if (!plan.dir.empty()) add(plan.dir);
  for (const auto* p : {&plan.ego, &plan.tracks, &plan.jsonl, &plan.video, &plan.summary, &plan.stereo_boxes,
                        &plan.stereo_motion, &plan.particles}) {
    if (!p->empty()) add(p->parent_path());
  }
  if (!plan.frames_dir.empty()) add(plan.frames_dir);
  for (const auto& d : dirs) {
    std::error_code ec;
    fs::create_directories(d, ec);
    if (ec) throw InputError(fmt::format("{}: cannot create folder: {}", d.string(), ec.message()));
    const fs::path file = d / ".egotrack.lock";
    const int fd = ::open(file.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
    if (fd < 0) throw InputError(fmt::format("{}: cannot create the lock file: {}", file.string(), std::strerror(errno)));
    if (::flock(fd, LOCK_EX | LOCK_NB) != 0) {
      ::close(fd);
      throw InputError(fmt::format("{}: another egotrack run is writing to this folder (lock {})", d.string(),
                                   file.string()));
    }
    fds_.push_back(fd);
  }
}

OutputLock::~OutputLock() {
  for (const int fd : fds_) ::close(fd);  // closing releases the flock
}

}  // namespace egotrack::cli
