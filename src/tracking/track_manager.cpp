#include "egotrack/tracking/track_manager.hpp"

#include <algorithm>
#include <cmath>

#include "egotrack/core/boxes.hpp"

namespace egotrack {
namespace {

constexpr double kForbidden = 1e18;
constexpr double kConfidenceRate = 0.3;

cv::Point2d centre_of(const cv::Rect2d& b) { return {b.x + 0.5 * b.width, b.y + 0.5 * b.height}; }

cv::Rect2d box_at(cv::Point2d centre, double w, double h) { return {centre.x - 0.5 * w, centre.y - 0.5 * h, w, h}; }

// At least `share` of `box` lies inside `view`.
bool in_view(const cv::Rect2d& box, const cv::Rect2d& view, double share) {
  const double area = box_area(box);
  return area > 0.0 && intersection_area(box, view) >= share * area;
}

// Per axis, the predicted velocity clamped between the displacements of the box's two edges
// from `was` (the previous box carried by the ego-motion) to `now`; an edge on the frame
// border (cut there, not the object's) is left out, and both cut gives the centre's.
cv::Point2d edge_velocity(const cv::Rect2d& was, const cv::Rect2d& now, cv::Point2d predicted, cv::Size frame) {
  auto axis = [](double was_lo, double was_hi, double lo, double hi, double v, double size) {
    const double d_lo = lo - was_lo, d_hi = hi - was_hi;
    const bool cut_lo = size > 0 && lo <= 1.0, cut_hi = size > 0 && hi >= size - 1.0;
    if (cut_lo && cut_hi) return 0.5 * (d_lo + d_hi);
    if (cut_lo) return d_hi;
    if (cut_hi) return d_lo;
    return std::clamp(v, std::min(d_lo, d_hi), std::max(d_lo, d_hi));
  };
  return {axis(was.x, was.x + was.width, now.x, now.x + now.width, predicted.x, frame.width),
          axis(was.y, was.y + was.height, now.y, now.y + now.height, predicted.y, frame.height)};
}

}  // namespace

TrackManager::TrackManager(const TrackManagerConfig& config) : config_((validate(config), config)) {}

void TrackManager::reset() {
  entries_.clear();
  out_.clear();
  backfilled_.clear();
  last_frame_ = 0;
}

void TrackManager::move_through(Entry& e, const EgoMotion& ego) const {
  Track& t = e.track;
  cv::Point2d c = centre_of(t.box);
  double w = t.box.width, h = t.box.height;
  if (ego.ok) {
    const Warp& warp = ego.warp;
    const cv::Point2d m = warp.map(c);
    // Local scale of the warp at the centre, from its Jacobian (finite differences work for
    // every model); rotation does not inflate the box the way mapping corners would.
    const cv::Point2d jx = warp.map(c + cv::Point2d(1, 0)) - m, jy = warp.map(c + cv::Point2d(0, 1)) - m;
    const double scale = std::sqrt(std::abs(jx.x * jy.y - jx.y * jy.x));
    if (std::isfinite(scale) && scale > 0.0) w *= scale, h *= scale;
    const cv::Point2d v = jx * t.velocity.x + jy * t.velocity.y;  // velocity turns with the scene
    t.velocity = v;
    c = m;
    e.birth = warp.map(e.birth);
    for (auto& p : t.trail) p = warp.map(p);
  }
  t.box = box_at(c, w, h);
  t.centre = c;
}

double TrackManager::own_speed(const Entry& e) const {
  // Before a second hit there is no displacement since birth: the cluster's own shift, when it
  // measured one, is the same quantity measured on the pair.
  if (e.track.age == 0) return e.birth_speed;
  const cv::Point2d d = e.track.centre - e.birth;
  return std::hypot(d.x, d.y) / std::max(1, e.track.age);
}

const std::vector<Track>& TrackManager::update(std::span<const Cluster> clusters, const EgoMotion& ego, int frame,
                                               cv::Size frame_size, int step) {
  // Ended tracks were reported last time: drop them now.
  std::erase_if(entries_, [](const Entry& e) { return !e.live; });
  backfilled_.clear();

  // 1. Ego-motion first, then the track's own motion.
  for (auto& e : entries_) {
    move_through(e, ego);  // warped previous box (the "where it was", in this frame)
  }
  const auto n_tracks = static_cast<int>(entries_.size());
  const auto n_clusters = static_cast<int>(clusters.size());

  // 2. Gated assignment on centre distance to the predicted box.
  cost_.rows = n_tracks;
  cost_.cols = n_clusters;
  cost_.cost.assign(static_cast<std::size_t>(n_tracks) * n_clusters, kForbidden);
  for (int r = 0; r < n_tracks; ++r) {
    const Track& t = entries_[static_cast<std::size_t>(r)].track;
    const cv::Rect2d predicted = t.box + cv::Point2d(t.velocity);
    const cv::Point2d pc = centre_of(predicted);
    for (int c = 0; c < n_clusters; ++c) {
      const cv::Rect2d& b = clusters[static_cast<std::size_t>(c)].box;
      const cv::Point2d d = centre_of(b) - pc;
      const double dist = std::hypot(d.x, d.y);
      const bool in_gate = dist < config_.gate || (config_.min_iou_gate > 0.0 && iou(predicted, b) > config_.min_iou_gate);
      if (in_gate) cost_.cost[static_cast<std::size_t>(r) * n_clusters + c] = dist;
    }
  }
  solve_assignment(cost_, kForbidden, match_, assignment_);  // all -1 when either side is empty
  const std::vector<int>& match = match_;

  // 3. Update matched, coast unmatched.
  const double s = config_.box_smoothing;
  const int end_after = std::max(1, config_.max_misses);
  const bool clip = config_.min_visible_share > 0.0 && !frame_size.empty();
  const cv::Rect2d view(0, 0, frame_size.width, frame_size.height);
  cluster_used_.assign(clusters.size(), 0);
  for (int r = 0; r < n_tracks; ++r) {
    Entry& e = entries_[static_cast<std::size_t>(r)];
    Track& t = e.track;
    t.age = frame - e.birth_frame;
    const cv::Point2d warped_centre = t.centre;
    const cv::Rect2d warped = t.box;
    const cv::Rect2d predicted = warped + cv::Point2d(t.velocity);
    const int c = match[static_cast<std::size_t>(r)];
    if (c >= 0) {
      cluster_used_[static_cast<std::size_t>(c)] = 1;
      const cv::Rect2d& m = clusters[static_cast<std::size_t>(c)].box;
      t.box = cv::Rect2d(s * predicted.x + (1 - s) * m.x, s * predicted.y + (1 - s) * m.y,
                         s * predicted.width + (1 - s) * m.width, s * predicted.height + (1 - s) * m.height);
      const cv::Point2d measured_velocity =
          config_.edge_velocity ? edge_velocity(warped, m, t.velocity, frame_size)
                                : centre_of(m) - warped_centre;
      t.velocity = s * t.velocity + (1 - s) * measured_velocity;
      ++t.hits;
      t.misses = 0;
      t.confidence += kConfidenceRate * (1.0 - t.confidence);
    } else {
      t.box = predicted;
      // Out of view the object cannot be seen: that is no miss, but it cannot coast forever.
      if (clip && !in_view(predicted, view, config_.min_visible_share)) {
        ++e.unseen;
      } else {
        ++t.misses;
      }
      t.confidence -= kConfidenceRate * t.confidence;
    }
    if (c >= 0 || !clip || in_view(t.box, view, config_.min_visible_share)) e.unseen = 0;
    t.centre = centre_of(t.box);
    if (config_.trail_length > 0) {
      if (static_cast<int>(t.trail.size()) >= config_.trail_length) t.trail.erase(t.trail.begin());
      t.trail.push_back(t.centre);
    }
    if (t.misses >= end_after || e.unseen > config_.max_unseen) {
      e.live = false;
    } else if (t.state == TrackState::Tentative && t.hits >= config_.confirm_hits &&
               own_speed(e) >= config_.min_own_speed) {
      t.state = TrackState::Confirmed;
      backfilled_.insert(backfilled_.end(), e.pending.begin(), e.pending.end());
      e.pending = {};  // a confirmed track keeps none
    }
    if (!e.live) t.state = t.state == TrackState::Confirmed ? TrackState::Ended : TrackState::Tentative;
  }
  // Never-confirmed tracks that end vanish without a report.
  std::erase_if(entries_, [](const Entry& e) { return !e.live && e.track.state != TrackState::Ended; });

  // 4. Births.
  const int gap = step > 0 ? step : last_frame_ > 0 && last_frame_ < frame ? frame - last_frame_ : 1;
  last_frame_ = frame;
  for (int c = 0; c < n_clusters; ++c) {
    if (cluster_used_[static_cast<std::size_t>(c)]) continue;
    const Cluster& cl = clusters[static_cast<std::size_t>(c)];
    Entry e;
    e.track.id = next_id_++;
    e.track.box = cl.box;
    e.track.centre = centre_of(cl.box);
    e.track.velocity = cl.velocity;  // the particles' own velocity is the best first guess
    e.track.hits = 1;
    e.track.confidence = kConfidenceRate;
    if (config_.trail_length > 0) e.track.trail.push_back(e.track.centre);
    e.birth = e.track.centre;
    e.birth_frame = frame;
    if (cl.shift_measured) e.birth_speed = std::hypot(cl.shift.x, cl.shift.y) / gap;
    if (config_.confirm_hits <= 1 && own_speed(e) >= config_.min_own_speed) e.track.state = TrackState::Confirmed;
    entries_.push_back(std::move(e));
  }

  out_.resize(entries_.size());
  std::size_t n_out = 0;
  for (Entry& e : entries_) {
    if (clip && !in_view(e.track.box, view, config_.min_visible_share)) continue;
    Track& t = out_[n_out++];
    t = e.track;  // reuses trail capacity
    if (clip) t.box &= view;
    if (config_.backfill > 0 && t.state == TrackState::Tentative) {
      if (static_cast<int>(e.pending.size()) >= config_.backfill) e.pending.erase(e.pending.begin());
      e.pending.push_back(BoxRecord{frame, t.id, t.box, t.confidence, -1});
    }
  }
  out_.resize(n_out);
  return out_;
}

std::vector<Track> TrackManager::confirmed() const {
  std::vector<Track> out;
  for (const auto& e : entries_) {
    if (e.live && e.track.state == TrackState::Confirmed) out.push_back(e.track);
  }
  return out;
}

}  // namespace egotrack
