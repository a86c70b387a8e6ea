#pragma once
/// @file track_manager.hpp
/// Turns per-frame clusters into tracks with stable ids: carry the tracks through the
/// frame's ego-motion, associate by gated Hungarian assignment, confirm, coast, end.

#include <span>
#include <vector>

#include "egotrack/core/assignment.hpp"
#include "egotrack/tracking/config.hpp"
#include "egotrack/core/types.hpp"

namespace egotrack {

/// Track bookkeeping (one instance per sequence).
///
/// Per update: every live track's box, centre, trail and birth point are mapped through
/// `ego.warp` (when ego.ok; centre by the full model, size by the warp's local scale
/// sqrt|det J|), then moved by the track's own velocity. Tracks and clusters are associated
/// by minimum total centre distance, pairs farther than `gate` forbidden (unless their IoU
/// exceeds `min_iou_gate` > 0). A matched track: box = s * predicted + (1 - s) * measured
/// (s = box_smoothing), velocity likewise from the measured own displacement, hits + 1,
/// misses = 0. An unmatched track coasts on its prediction; after max(1, max_misses)
/// consecutive misses it ends. An unmatched cluster starts a tentative track with a new id
/// (ids start at 1 and are never reused). A tentative track is confirmed once hits >=
/// confirm_hits and its own speed (displacement from its warped birth point / age; on the
/// birth frame the cluster's measured own shift / step, 0 when it measured none) reaches
/// min_own_speed. Confidence is an exponential average of hit (1) / miss (0), rate 0.3.
/// Ended confirmed tracks are reported once with state Ended, then dropped; tentative tracks
/// that end are dropped silently (they were never reported as objects). Given the frame's
/// size, a track with less than min_visible_share of its box inside the frame is kept (it
/// coasts, and can be matched when it comes back into view) but not returned, and the boxes
/// returned are clipped to the frame; frames out of view are not misses, a track ends after
/// more than max_unseen of them in a row. With backfill > 0, the boxes a tentative track would
/// have been returned with (in view, clipped) are kept, up to the last `backfill` of them,
/// and handed out by backfilled() in the update that confirms it.
class TrackManager {
 public:
  /// Validates `config` (throws ConfigError naming the key).
  explicit TrackManager(const TrackManagerConfig& config);

  /// Advances to frame `frame` (Frame::index) with this frame's clusters and the ego-motion
  /// from the previous processed frame. Returns all tracks of this frame: tentative,
  /// confirmed and those that ended now (with `frame_size`, those in view; see the class).
  /// `step`: frames since the previous processed frame (the pair the clusters' own shifts were
  /// measured on); 0 = the frames since the previous update (1 on the first). Valid until the
  /// next update.
  const std::vector<Track>& update(std::span<const Cluster> clusters, const EgoMotion& ego, int frame,
                                   cv::Size frame_size = {}, int step = 0);

  /// The confirmed live tracks after the last update.
  [[nodiscard]] std::vector<Track> confirmed() const;
  /// The tracks the last update returned.
  [[nodiscard]] const std::vector<Track>& tracks() const { return out_; }
  /// The boxes of earlier frames of the tracks the last update confirmed (backfill > 0): for
  /// each, the frames it was tentative in, oldest first, as it would have been returned
  /// (frame, id, box, confidence then). Empty when backfill is 0. Valid until the next update.
  [[nodiscard]] const std::vector<BoxRecord>& backfilled() const { return backfilled_; }
  /// Forgets every track (ids continue, they are never reused).
  void reset();
  [[nodiscard]] const TrackManagerConfig& config() const { return config_; }

 private:
  struct Entry {
    Track track;
    cv::Point2d birth;      // birth centre, carried into the current frame
    int birth_frame = 0;
    int unseen = 0;         // consecutive frames out of view (not misses)
    double birth_speed = 0.0;  // own speed at birth from the cluster's measured shift, pixels/frame
    bool live = true;
    std::vector<BoxRecord> pending;  // its returned boxes while tentative (backfill)
  };
  void move_through(Entry& e, const EgoMotion& ego) const;
  [[nodiscard]] double own_speed(const Entry& e) const;

  TrackManagerConfig config_;
  std::vector<Entry> entries_;
  std::vector<Track> out_;
  std::vector<BoxRecord> backfilled_;
  CostMatrix cost_;
  AssignmentWorkspace assignment_;
  std::vector<int> match_;
  std::vector<char> cluster_used_;
  int next_id_ = 1;
  int last_frame_ = 0;  // frame of the previous update (0 = none)
};

}  // namespace egotrack
