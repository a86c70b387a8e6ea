#pragma once
/// @file tracking/config.hpp
/// Settings of tracking: the adaptive particle filter, the clustering of its particles and
/// the track manager, with the description of their keys (core/config_keys.hpp).

#include <string_view>

#include "egotrack/core/config_keys.hpp"

namespace egotrack {

/// Adaptive particle filter (seed 001 Eq. 7-9, KLD-sampling after Fox 2003).
struct ParticleFilterConfig {
  static constexpr std::string_view key_path = "filter";
  int n_min = 500;  ///< KLD lower bound on the particle count.
  int n_max = 5000;  ///< KLD upper bound.
  double kld_epsilon = 0.05;  ///< KLD error bound epsilon.
  double kld_delta = 0.01;  ///< KLD: bound holds with probability 1 - delta.
  double bin_size = 8.0;  ///< KLD histogram bin side, pixels (position).
  double bin_velocity = 4.0;  ///< KLD histogram bin side, pixels/frame (velocity).
  int window = 9;  ///< m, side of the likelihood window of Eq. 9, pixels (odd).
  double likelihood_floor = 1e-3;  ///< Added to every window mean, so no weight is 0.
  /// 1 is Eq. 9 as written; 2 favours the strongest object so much that weaker ones starve
  /// (docs/tracking.md, "Choosing defaults").
  double likelihood_power = 1.0;
  double position_noise = 2.0;  ///< Std of the position noise of Eq. 8, pixels.
  double velocity_noise = 1.0;  ///< Std of the velocity random walk, pixels/frame.
  double velocity_damping = 0.9;  ///< v(t+1) = damping * v(t) + noise.
  double inject_evidence = 0.10;  ///< Share of each generation drawn fresh from I_d.
  double inject_uniform = 0.02;  ///< Share drawn uniformly over the frame.
  /// Modes are connected components of the particles' occupancy grid (cells of bin_size), so
  /// one strong object does not starve the others. Needs a model with positions.
  double mode_balance = 1.0;
  unsigned seed = 1;  ///< Random seed; the same seed gives the same particles.
  int chunk = 256;  ///< Particles per random stream (fixed, thread-independent).
};

template <class Keys>
void describe(Keys& k, ParticleFilterConfig& c) {
  k(c.n_min, "n_min", "KLD lower bound on the particle count.", at_least(1));
  k(c.n_max, "n_max", "KLD upper bound on the particle count.", in(1, 10'000'000));
  k.rule(c.n_min <= c.n_max, "n_min", "not exceed {n_max}");
  k(c.kld_epsilon, "kld_epsilon", "KLD error bound epsilon.", in_open(0, 1));
  k(c.kld_delta, "kld_delta", "KLD: the bound holds with probability 1 - delta.", in_open(1e-9, 1));
  k(c.bin_size, "bin_size", "KLD histogram bin side for position, pixels.", positive().scales());
  k(c.bin_velocity, "bin_velocity", "KLD histogram bin side for velocity, pixels/frame.", positive().scales());
  k(c.window, "window", "Side m of the likelihood window of Eq. 9, pixels.", at_least(1).odd().scales());
  k(c.likelihood_floor, "likelihood_floor", "Added to every window mean, so no weight is 0.", positive());
  k(c.likelihood_power, "likelihood_power", "Weight = (mean + floor)^power; sharpens Eq. 9.", positive());
  k(c.position_noise, "position_noise", "Std of the position noise of Eq. 8, pixels.", non_negative().scales());
  k(c.velocity_noise, "velocity_noise", "Std of the velocity random walk, pixels/frame.", non_negative().scales());
  k(c.velocity_damping, "velocity_damping", "v(t+1) = damping * v(t) + noise.", share());
  k(c.inject_evidence, "inject_evidence", "Share of each generation drawn fresh from the difference image.", share());
  k(c.inject_uniform, "inject_uniform", "Share of each generation drawn uniformly over the frame.", share());
  k.rule(c.inject_evidence + c.inject_uniform <= 1.0, "inject_evidence", "not exceed 1 together with {inject_uniform}");
  k(c.mode_balance, "mode_balance",
    "Rescale each mode of mass M to M^mode_balance before resampling (1 = plain weights, 0 = equal modes).", share());
  k(c.seed, "seed", "Random seed; the same seed gives the same particles.");
  k(c.chunk, "chunk", "Particles per random stream (fixed, so results do not depend on threads).", at_least(1));
}

/// Clustering of particles into object boxes.
struct ClusterConfig {
  static constexpr std::string_view key_path = "cluster";
  double cell = 6.0;  ///< Occupancy grid cell, pixels.
  /// Low, because one particle set over several objects gives a weak object a small share;
  /// confirmation (tracks) filters noise.
  double min_mass = 0.005;
  int min_particles = 8;  ///< ... or with fewer particles.
  /// So that stray low-weight particles neither form nor bridge clusters.
  double min_cell_weight = 0.5;
  bool grow_box = true;  ///< Grow the box over the support of I_d.
  double support_threshold = 0.08;  ///< I_d above this is support.
  /// Faint objects keep their extent, strong ones keep residue out.
  double support_relative = 0.5;
  double max_box_area = 0.5;  ///< Boxes larger than this share of the frame are dropped.
  /// The support also takes the pixels that move with the cluster: where the current frame is
  /// explained by the previous one shifted by the cluster's own measured shift clearly better
  /// than by the scene (no shift). A body moving as one piece then fills between its edges,
  /// and two clusters on it (same shift) merge; clusters whose shifts differ never merge.
  bool motion_region = true;
  /// The own shift is searched (integer pixels) this far around the particles' mean velocity:
  /// its stationary spread is velocity_noise / sqrt(1 - damping^2) = 2.3 px/frame by default.
  /// At a step of N frames the search reaches N times as far (ParticleClusterer's step).
  int motion_search = 3;
  /// A pixel moves with the cluster when the shift's 5x5 mean residual is below this share of
  /// the scene's: the shift must explain it at least twice as well.
  double motion_ratio = 0.5;
  /// ... and the scene's 5x5 mean residual is above this many grey levels: a patch below one
  /// quantisation step fits every shift; above it the ratio over 25 pixels decides (sensor
  /// noise alone gives ratios near 1, ~15 % spread).
  double motion_contrast = 1.0;
  /// ... or the shift's 5x5 residual is below the scene's by this many standard deviations of
  /// that difference under sensor noise alone (the noise from the frame's median residual):
  /// on weak texture (fur at a small size) the scene's residual is a few grey levels, a clear
  /// difference over 25 pixels though not a ratio of 2. 3: the usual three-sigma test (one
  /// patch in 740 of noise alone passes). 0 = the ratio alone.
  double motion_significance = 3.0;
  /// Two clusters that each measured their own shift, the same within 1 px, and whose grown
  /// boxes overlap are one body even where their supports do not touch: a weakly textured
  /// middle (a bear's flank between its moving legs) leaves a gap no flood bridges.
  bool merge_overlapping = true;
  /// A cluster whose support the previous frame explains as a moving cluster's body moved on
  /// (warped_prev(x) = current(x + shift): the body was there and has left) is the band that
  /// body just uncovered: it joins that body, carried by the shift to where that part of it is
  /// now. The test is the motion_ratio one, run backwards; a lighter cluster that measured a
  /// shift of its own (a band or a straight edge fits some wrong shift: the aperture problem)
  /// joins only where the body's explains it better than its own. Searched within the body's
  /// growth window and within such a window (twice its size, at least 32 px, on each side)
  /// around the body's support.
  bool join_traces = true;
  /// Where the evidence carries a disparity (MotionEvidence::disparity: the stereo path), two
  /// things whose images touch are one object only at one depth: a grid cell joins a cluster,
  /// a pixel its support and two supports each other only when their disparities d1, d2 agree,
  /// |d1 - d2| <= depth_split * max(d1, d2) + depth_noise. Disparity is f B / Z, so the
  /// relative term is a depth extent: 0.1 = an object at most a tenth of its distance deep
  /// (a walker's half metre at 5 m), and walkers side by side, one 1 m behind the other at
  /// 5-10 m, stay apart. 0 = off (depth is ignored).
  double depth_split = 0.1;
  /// ... plus this many pixels of disparity noise (a block matcher's sub-pixel error on
  /// texture; SGBM's is about a quarter to half a pixel).
  double depth_noise = 0.5;
};

template <class Keys>
void describe(Keys& k, ClusterConfig& c) {
  k(c.cell, "cell", "Occupancy grid cell, pixels.", at_least(1).scales());
  k(c.min_mass, "min_mass", "Drop clusters lighter than this share of the total weight.", share());
  k(c.min_particles, "min_particles", "Drop clusters with fewer particles than this.", at_least(1));
  k(c.min_cell_weight, "min_cell_weight",
    "A grid cell is occupied when its weight reaches this multiple of the mean particle weight (1/N).", non_negative());
  k(c.grow_box, "grow_box", "Grow the box over the connected support of the difference image near the cluster.");
  k(c.support_threshold, "support_threshold", "Difference above this counts as support when growing the box.", share());
  k(c.support_relative, "support_relative",
    "Per cluster, support above min(support_threshold, max(this * mean difference in the core box, 0.02)); 0 = fixed.",
    share());
  k(c.max_box_area, "max_box_area", "Drop boxes larger than this share of the frame.", in_open_closed(0, 1));
  k(c.motion_region, "motion_region",
    "Grow the box also over pixels the cluster's own shift explains better than the scene; merge only clusters that "
    "shift alike.");
  k(c.motion_search, "motion_search", "Search radius of the cluster's own shift around its particles' velocity, pixels.",
    in(0, 16).scales());
  k(c.motion_ratio, "motion_ratio",
    "A pixel moves with the cluster when its residual under the own shift is below this share of the scene's.",
    in_open(0, 1));
  k(c.motion_contrast, "motion_contrast",
    "... and the scene's 5x5 mean residual exceeds this many grey levels (uniform patches fit any shift).",
    in(0, 255));
  k(c.motion_significance, "motion_significance",
    "... or the shift's 5x5 residual is below the scene's by this many noise standard deviations (0 = the ratio "
    "alone).",
    in(0, 100));
  k(c.merge_overlapping, "merge_overlapping",
    "Merge two clusters that shift alike (motion_region) whose grown boxes overlap, even where their supports do not "
    "touch.");
  k(c.join_traces, "join_traces",
    "Join a cluster without a shift of its own to the moving cluster whose body the previous frame shows there "
    "(the band it uncovered), carried by that cluster's shift.");
  k(c.depth_split, "depth_split",
    "With a disparity in the evidence (stereo): cells, pixels and supports join only when |d1 - d2| <= this * "
    "max(d1, d2) + depth_noise (a depth extent of this share of the distance); 0 = off.",
    in(0, 10));
  k(c.depth_noise, "depth_noise", "... plus this disparity noise, pixels.", in(0, 100));
}

/// Track management: association, confirmation, smoothing.
struct TrackManagerConfig {
  static constexpr std::string_view key_path = "tracks";
  double gate = 60.0;  ///< Max centre distance for association, pixels.
  double min_iou_gate = 0.0;  ///< Alternatively accept when IoU exceeds this (0 = unused).
  int confirm_hits = 3;  ///< Hits to turn tentative into confirmed.
  int max_misses = 4;  ///< Misses to end a track.
  double box_smoothing = 0.5;  ///< Exponential smoothing of the box (0 = none, 1 = frozen).
  int trail_length = 20;  ///< Centres kept for drawing.
  /// The centre's displacement from its birth position (carried through every frame's
  /// ego-motion), divided by its age. Parallax residue along depth edges stays (nearly) put
  /// once the ego-motion is removed, so it stays tentative.
  double min_own_speed = 0.5;
  /// A track is reported only while this share of its box lies inside the frame, and its
  /// reported box is clipped to the frame: the evidence covers only the frame, so the part
  /// outside is a guess, and a track carried out of view by the camera (a pan, a big step)
  /// keeps coasting unreported. 0 = report every box as it is.
  double min_visible_share = 0.5;
  /// Out of view (min_visible_share) a track cannot be seen, so those frames are not misses;
  /// after more than this many of them in a row it ends. 1 s at 30 frames/s.
  int max_unseen = 30;
  /// A track is reported only once confirmed, so the frames it was tentative in (the first
  /// confirm_hits - 1 of them, at a stride a large part of a short run) are lost. With this
  /// above 0, a track's boxes of up to this many earlier processed frames while tentative are
  /// handed out when it is confirmed (TrackManager::backfilled): offline outputs write them.
  int backfill = 0;
  /// A box edge that moves is evidence of the object's motion only as far as the opposite
  /// edge agrees: the measured velocity per axis is the predicted one clamped between the two
  /// edges' displacements (equal for a box that moves rigidly), and the edge that the frame
  /// border cuts is left out. A box that grows over a part (a leg, a shadow, support that
  /// joins) changes its extent, not its velocity; off = the centre's displacement.
  bool edge_velocity = true;
};

template <class Keys>
void describe(Keys& k, TrackManagerConfig& c) {
  k(c.gate, "gate", "Maximum centre distance for association, pixels.", positive().scales());
  k(c.min_iou_gate, "min_iou_gate", "Also accept an association when IoU exceeds this (0 = unused).", share());
  k(c.confirm_hits, "confirm_hits", "Hits that turn a tentative track into a confirmed one.", at_least(1));
  k(c.max_misses, "max_misses", "Misses that end a track.", non_negative());
  k(c.box_smoothing, "box_smoothing", "Exponential smoothing of the box (0 = none, towards 1 = frozen).",
    in_closed_open(0, 1));
  k(c.trail_length, "trail_length", "Centres kept for drawing the trail.", non_negative());
  k(c.edge_velocity, "edge_velocity",
    "Measured velocity per axis: the predicted one clamped between the displacements of the box's two edges (the "
    "edge at the frame border left out); off = the centre's displacement.");
  k(c.min_own_speed, "min_own_speed",
    "Confirm a track only when it moves on its own (ego-motion removed) at this many pixels/frame; 0 = off.",
    non_negative().scales());
  k(c.min_visible_share, "min_visible_share",
    "Report a track only while this share of its box is inside the frame, clipped to it; 0 = report boxes as they are.",
    share());
  k(c.max_unseen, "max_unseen",
    "Frames in a row out of view (not misses) after which a track ends; with min_visible_share > 0.", non_negative());
  k(c.backfill, "backfill",
    "On confirmation, also report the track's boxes of up to this many earlier processed frames it was tentative in "
    "(offline outputs); 0 = off.",
    in(0, 1000));
}

/// Throw ConfigError naming the first bad key.
void validate(const ParticleFilterConfig& c);
void validate(const ClusterConfig& c);
void validate(const TrackManagerConfig& c);

}  // namespace egotrack
