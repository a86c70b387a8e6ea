#include "track_outputs.hpp"

#include <algorithm>

#include <fmt/format.h>

namespace egotrack::cli {
using json = nlohmann::json;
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

json TrackOutputs::close() {
  json outputs = json::object();
  if (ego_) { ego_->close(); outputs["ego"] = plan_.ego.string(); }
  if (tracks_) { tracks_->close(); outputs["tracks"] = plan_.tracks.string(); }
  if (jsonl_) { jsonl_->commit(); outputs["jsonl"] = plan_.jsonl.string(); }
  if (video_) { video_->close(); outputs["video"] = video_->path().string(); }
  if (pngs_) { pngs_->close(); outputs["frames_dir"] = plan_.frames_dir.string(); }
  if (stereo_boxes_) { stereo_boxes_->close(); outputs["stereo_boxes"] = plan_.stereo_boxes.string(); }
  if (stereo_motion_) { stereo_motion_->commit(); outputs["stereo_motion"] = plan_.stereo_motion.string(); }
  return outputs;
}

}  // namespace egotrack::cli
