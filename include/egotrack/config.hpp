#pragma once
/// @file config.hpp
/// Every tunable of every stage, as plain structs with documented defaults.
///
/// All validation lives in one place, `validate()` (src/config.cpp): it throws ConfigError
/// whose message names the key (e.g. "filter.n_min (6000) must not exceed filter.n_max
/// (5000)"). Stages call it on construction, so a bad value never reaches an algorithm.

#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "egotrack/core/types.hpp"

namespace egotrack {

/// Where correspondences come from.
enum class FeatureKind : std::uint8_t {
  Klt,  ///< goodFeaturesToTrack + pyramidal Lucas-Kanade (Jung-Sukhatme's choice; default).
  Orb,  ///< ORB descriptors, brute-force Hamming matching with a cross check.
  Sift  ///< SIFT descriptors (features2d in OpenCV 4.6), L2 matching with a ratio test.
};
[[nodiscard]] std::string_view to_string(FeatureKind kind);
[[nodiscard]] FeatureKind parse_feature_kind(std::string_view name);

/// Correspondence extraction (KLT tracking or descriptor matching).
struct FeatureConfig {
  FeatureKind kind = FeatureKind::Klt;
  /// Corners (KLT) or keypoints (ORB/SIFT) per frame. KLT defaults (200 corners found at
  /// half resolution, window 11) cost ~1.5 ms per 320x240 pair at the accuracy of 300 /
  /// full resolution / 21 on generated sequences (docs/registration.md).
  int max_features = 200;
  double quality_level = 0.01;    ///< goodFeaturesToTrack quality level.
  double min_distance = 8.0;      ///< Minimum corner spacing, pixels.
  int klt_window = 11;            ///< Lucas-Kanade window side, pixels.
  int klt_levels = 3;             ///< Pyramid levels above the base image.
  double max_fb_error = 1.0;      ///< Forward-backward LK check: drop tracks that err more, px.
  /// Pyramid level whose image goodFeaturesToTrack runs on (0 = full resolution; 1 = half,
  /// about 3x cheaper); corners are scaled back to full resolution, where LK tracks them.
  /// At most klt_levels.
  int detect_level = 1;
  int klt_iterations = 30;        ///< Lucas-Kanade iterations per level (and epsilon 0.01 px).
  /// Spread the KLT corners over a grid x grid partition of the frame: each cell takes at
  /// most max_features / grid^2 of the strongest corners first, the rest of the budget goes
  /// to the strongest left over. So a large textured object cannot take most of the corners
  /// and with them the fit. 0 or 1 = off (the strongest corners anywhere). 4 raised DAVIS
  /// recall at full size from 0.527 to 0.618 and FBMS bear02's from 0.579 to 0.789, the
  /// generated sequences unchanged (docs/tracking.md, "Choosing the defaults").
  int grid = 4;
  double ratio = 0.8;             ///< Lowe ratio test for SIFT.
  int min_correspondences = 12;   ///< Fewer than this: EgoMotion::ok = false.
};

/// Which estimator turns correspondences (or images) into an EgoMotion.
enum class EstimatorKind : std::uint8_t { TwoPass, ThreeBest, Ransac, FourierMellin, Epipolar };
[[nodiscard]] std::string_view to_string(EstimatorKind kind);
[[nodiscard]] EstimatorKind parse_estimator_kind(std::string_view name);

/// Jung-Sukhatme two-pass (iterated) least squares (seed 001, 3.1.3).
struct TwoPassConfig {
  /// Inlier threshold, pixels: |f(t+1) - T0(f(t))| < epsilon. When `robust_epsilon` is on,
  /// the threshold of each pass is median(r) + mad_factor * 1.4826 * MAD(r) over all
  /// residuals r, clamped to [epsilon_min, epsilon] (the sweep is in docs/registration.md).
  double epsilon = 2.0;
  bool robust_epsilon = true;
  double mad_factor = 3.0;
  double epsilon_min = 0.5;
  /// Two passes are Jung-Sukhatme's minimum; iterate until the inlier set stops changing.
  int max_passes = 5;
  /// Before thresholding, refit up to `trim_passes` times on the share `trim` of the
  /// correspondences with the smallest residuals (least-trimmed-squares concentration), so a
  /// T0 pulled off by moving objects does not lock the inlier set (docs/registration.md).
  /// trim_passes = 0 gives plain Jung-Sukhatme.
  double trim = 0.3;
  int trim_passes = 3;
};

/// Seed 001's closed-form affine from the three best matches (3.1.4).
struct ThreeBestConfig {
  /// Reject triples whose triangle is smaller than this share of the frame area.
  double min_triangle_area = 0.1;
  /// How far down the ranking the worst match of the triple may be (the scan stops at the
  /// first qualifying triple, so this only bounds the cost when none qualifies).
  int candidates = 100;
};

/// OpenCV's RANSAC fit (estimateAffine2D / findHomography), the baseline.
struct RansacConfig {
  double threshold = 1.0;  ///< Reprojection threshold, pixels.
  int max_iters = 2000;
  double confidence = 0.995;
};

/// Fourier-Mellin similarity registration (seed 000, 3.I).
struct FourierMellinConfig {
  double min_peak = 0.05;     ///< Phase-correlation response below this: ok = false.
  int log_polar_size = 256;   ///< Side of the log-polar image.
  /// Exponent of the Reddy-Chatterji high-pass emphasis (1 - X)(2 - X) on the Fourier
  /// magnitudes; 0 = off.
  double high_pass = 1.0;
  /// Exponent w of the cross-power normalisation C / |C|^w in the log-polar correlation
  /// (1 = classic phase correlation, 0 = plain cross-correlation); see fourier_mellin.cpp.
  double polar_whitening = 0.5;
  /// Frames wider than this are registered on a copy downscaled by an integer factor
  /// (the warp is scaled back to full resolution). 0 = always full resolution.
  int max_work_width = 320;
  /// Try rotation theta + 180 degrees as well and keep the stronger translation peak (the
  /// Fourier magnitude alone cannot tell them apart).
  bool resolve_180 = true;
  /// Rotation-scale peaks tried (and up to 2 translation peaks each); the candidate that
  /// aligns most of the frame wins, so a large moving object does not capture the estimate.
  int candidates = 2;
  /// Refinement passes: phase correlation of a grid of patches between the warped previous
  /// frame and the current one, a robust similarity fit to their residual shifts. 0 = off.
  int refine_passes = 1;
  int refine_grid = 4;        ///< Patches per side of the refinement grid.
  /// Grey-level standard deviation below which a frame is too uniform to register.
  double min_texture = 2.0;
};

/// Seed 003's epipolar background split (epipolar.hpp): Harris corners with SIFT (or ORB)
/// descriptors, F from the IMU prior (or RANSAC without one), split by epipolar distance,
/// normalised eight-point refits, RANSAC, then the warp fitted on background points.
struct EpipolarConfig {
  FeatureKind descriptor = FeatureKind::Sift;  ///< sift or orb (klt is not a descriptor).
  int max_corners = 1000;         ///< Harris corners per frame.
  double harris_quality = 0.001;  ///< Corner response threshold relative to the strongest.
  double harris_k = 0.04;         ///< Harris detector free parameter.
  double min_distance = 6.0;      ///< Minimum corner spacing, pixels.
  double ratio = 0.7;             ///< Lowe ratio test on the two nearest descriptors.
  /// Keypoint size given to the descriptor, px (OpenCV's SIFT describes a patch of radius
  /// about 5 x size; ORB needs 31); 0 = the descriptor's default (SIFT 4, ORB 31).
  double descriptor_size = 0.0;
  double threshold = 1.0;         ///< Epipolar distance above which a feature is foreground, px.
  /// Threshold of the first split when F comes from the IMU, px; it steps down linearly to
  /// `threshold` over the iterations (the last split and the final one use `threshold`).
  /// The IMU's error shifts the epipolar lines (more where the flow is large), and a 1 px
  /// first split then refits on a skewed background. Measured on the 3-D scenes with IMU
  /// noise 0.1 deg + 0.02 m per frame: see docs/epipolar.md.
  double prior_threshold = 3.0;
  int iterations = 3;             ///< Split / eight-point refit rounds (seed 003: three suffice).
  /// Each refit first drops the split's background outliers by least median of squares
  /// (cv::FM_LMEDS) and fits the eight-point F on the rest; false = seed 003's plain
  /// eight-point fit on the whole background (followed movers near their epipolar lines when
  /// objects cover half the image: docs/epipolar.md).
  bool robust_refit = true;
  double ransac_confidence = 0.999;  ///< RANSAC F (no IMU, and the final outlier removal).
  /// Inlier threshold of the initial RANSAC F when there is no IMU, px. Tighter than
  /// `threshold`: at 1 px a wrong F that also explains part of an object often has more
  /// inliers than the true one (measured on the 3-D scenes: 79% split accuracy at 1 px,
  /// 94% at 0.3 px, forward path, 20% coverage).
  double ransac_threshold = 0.3;
  int min_background = 15;        ///< Fewer background features: EgoMotion::ok = false.
  /// Static-camera branch: when the IMU rotation is below `static_rotation_deg` and the
  /// translation below `static_translation` (metres), features are split by displacement:
  /// foreground when they moved more than `static_displacement` pixels.
  double static_rotation_deg = 0.05;
  double static_translation = 0.005;
  double static_displacement = 1.5;
  /// Fit the registration warp on the background features with RANSAC (ransac.threshold;
  /// picks the dominant plane) instead of least squares over all of them.
  bool robust_warp = false;
  /// Refine each descriptor match to sub-pixel with Lucas-Kanade started at the matched
  /// corner (window side `refine_window`, px; 0 = off). Not in seed 003: independently
  /// detected corners are often a different nearby corner, 1-5 px off, which the 1 px split
  /// then calls moving (see docs/epipolar.md for the measured effect).
  int refine_window = 11;
  double refine_max_shift = 6.0;  ///< Drop a match that refinement moves farther than this, px.
};

/// Ego-motion estimation.
struct EstimatorConfig {
  EstimatorKind kind = EstimatorKind::TwoPass;
  WarpModelKind model = WarpModelKind::Affine;
  FeatureConfig features;
  TwoPassConfig two_pass;
  ThreeBestConfig three_best;
  RansacConfig ransac;
  FourierMellinConfig fourier_mellin;
  EpipolarConfig epipolar;
};

/// Compensated difference (MotionEvidence).
struct CompensationConfig {
  int margin = 4;             ///< Shrink the valid region R by this many pixels.
  int blur = 3;               ///< Gaussian blur kernel side applied before differencing (0 = off).
  double noise_floor = 0.04;  ///< Differences below this (in [0,1]) are set to 0.
  /// Weigh the difference down where the warped frame has strong gradients (parallax and
  /// sub-pixel misregistration along edges): d' = d * g0 / (g0 + |grad|), g0 in grey levels
  /// per pixel. 0 = off. 20 raised DAVIS recall and precision and most generated sequences'
  /// F1 (docs/tracking.md, "Parallax residue").
  double gradient_suppression = 20.0;
  bool keep_raw_diff = true;  ///< Also compute the uncompensated difference (for panels).
};

/// Adaptive particle filter (seed 001 Eq. 7-9, KLD-sampling after Fox 2003).
struct ParticleFilterConfig {
  int n_min = 500;             ///< KLD lower bound on the particle count.
  int n_max = 5000;            ///< KLD upper bound.
  double kld_epsilon = 0.05;   ///< KLD error bound epsilon.
  double kld_delta = 0.01;     ///< KLD: bound holds with probability 1 - delta.
  double bin_size = 8.0;       ///< KLD histogram bin side, pixels (position).
  double bin_velocity = 4.0;   ///< KLD histogram bin side, pixels/frame (velocity).
  int window = 9;              ///< m, side of the likelihood window of Eq. 9, pixels (odd).
  double likelihood_floor = 1e-3;  ///< Added to every window mean, so no weight is 0.
  /// Weight = (mean + floor)^power. 1 is Eq. 9 as written; 2 sharpens it, which favours the
  /// strongest object so much that weaker ones starve (docs/tracking.md, "Choosing defaults").
  double likelihood_power = 1.0;
  double position_noise = 2.0;     ///< Std of the position noise of Eq. 8, pixels.
  double velocity_noise = 1.0;     ///< Std of the velocity random walk, pixels/frame.
  double velocity_damping = 0.9;   ///< v(t+1) = damping * v(t) + noise.
  double inject_evidence = 0.10;   ///< Share of each generation drawn fresh from I_d.
  double inject_uniform = 0.02;    ///< Share drawn uniformly over the frame.
  /// Before resampling, rescale each mode (connected component of the particles' occupancy
  /// grid, cells of bin_size) of mass M to M^mode_balance, so one strong object does not
  /// starve the others. 1 = plain Bayesian weights; 0 = every mode equal. Needs a model with
  /// positions (the default one has them).
  double mode_balance = 1.0;
  unsigned seed = 1;               ///< Random seed; the same seed gives the same particles.
  int chunk = 256;                 ///< Particles per random stream (fixed, thread-independent).
};

/// Particle clustering.
struct ClusterConfig {
  double cell = 6.0;            ///< Occupancy grid cell, pixels.
  /// Drop clusters lighter than this share of the weight. Low, because one particle set over
  /// several objects gives a weak object a small share; confirmation (tracks) filters noise.
  double min_mass = 0.005;
  int min_particles = 8;        ///< ... or with fewer particles.
  /// A grid cell is occupied when its weight reaches this multiple of the mean particle
  /// weight (1/N), so stray low-weight particles neither form nor bridge clusters.
  double min_cell_weight = 0.5;
  /// Grow the box over the connected support of I_d > support_threshold near the cluster.
  bool grow_box = true;
  double support_threshold = 0.08;
  /// Per cluster, the support threshold is min(support_threshold, max(support_relative * mean
  /// I_d in the core box, 0.02)): faint objects keep their extent, strong ones keep residue
  /// out. 0 = always support_threshold.
  double support_relative = 0.5;
  double max_box_area = 0.5;    ///< Boxes larger than this share of the frame are dropped.
};

/// Track management.
struct TrackManagerConfig {
  double gate = 60.0;           ///< Max centre distance for association, pixels.
  double min_iou_gate = 0.0;    ///< Alternatively accept when IoU exceeds this (0 = unused).
  int confirm_hits = 3;         ///< Hits to turn tentative into confirmed.
  int max_misses = 4;           ///< Misses to end a track.
  double box_smoothing = 0.5;   ///< Exponential smoothing of the box (0 = none, 1 = frozen).
  int trail_length = 20;        ///< Centres kept for drawing.
  /// Confirm a track only when it moves on its own: its centre's displacement from its
  /// birth position (carried through every frame's ego-motion), divided by its age, must
  /// reach this many pixels per frame. Parallax residue along depth edges stays (nearly) put
  /// once the ego-motion is removed, so it stays tentative. 0 = off.
  double min_own_speed = 0.5;
};

/// Where the edge mask of the threshold detector finds its straight edges.
enum class EdgeMaskSource : std::uint8_t {
  Frame,      ///< Canny on the current frame, kept where the warped previous frame has an edge
              ///< too (within edge_band): scene edges that misregistration lights up.
  Threshold,  ///< Seed 000's literal variant: the thresholded difference's own blobs.
};
[[nodiscard]] std::string_view to_string(EdgeMaskSource source);
[[nodiscard]] EdgeMaskSource parse_edge_mask_source(std::string_view name);

/// Seed 000's threshold detection pipeline (3.II) over the compensated difference: threshold,
/// edge mask, morphology, clustering into blobs, boxes filtered by size and fill.
struct DetectionConfig {
  /// Foreground is I_d > max(threshold, noise_factor * q-quantile of I_d over R), the
  /// quantile read from a histogram of I_d (no pixel sort).
  double threshold = 0.06;
  double quantile = 0.9;
  double noise_factor = 2.0;
  /// Shift-tolerant gate against misregistration (not in seed 000), px in [0, 1]: a pixel is
  /// "unexplained" when no shift of up to this much explains it, i.e. cur lies outside the
  /// range the warped previous frame takes over such shifts (linear between a pixel and its
  /// 8 neighbours) and that frame outside the same range of cur. Needs
  /// MotionEvidence::warped_prev (else skipped); 0 = off.
  double shift_tolerance = 1.0;
  /// Blobs with fewer unexplained pixels than this share of their foreground are dropped:
  /// residue of misregistered texture, not a moving object.
  double gate_min_share = 0.1;
  /// Gaussian blur side the gate applies to cur.gray first; must match the blur of
  /// MotionEvidence::warped_prev (compensation.blur), 0 = none.
  int gate_blur = 3;
  bool edge_mask = true;          ///< Mask out straight edges (registration errors).
  EdgeMaskSource edge_source = EdgeMaskSource::Threshold;
  double canny_low = 40.0;        ///< Canny hysteresis thresholds (grey levels).
  double canny_high = 120.0;
  /// An edge segment (8-connected Canny pixels, or a foreground blob for Threshold) whose
  /// cv::minAreaRect has long side / short side at least this is a straight edge.
  double edge_aspect = 6.0;
  int edge_min_length = 20;       ///< Segments whose oriented rectangle is shorter are kept.
  int edge_band = 3;              ///< Half-width added around a straight edge's rectangle, px.
  int close_size = 5;             ///< Side of the closing that joins broken lines (0 = off).
  int open_size = 0;              ///< Side of an opening after it that drops speckle (0 = off).
  /// Foreground pixels closer than this (px) end up in one blob (Euclidean clustering by
  /// dilation and connected components).
  int cluster_distance = 9;
  int min_pixels = 40;            ///< Blobs with fewer foreground pixels are dropped.
  int min_box_side = 6;           ///< Boxes narrower or lower than this are dropped, px.
  double min_fill = 0.15;         ///< Boxes whose foreground share is below this are dropped.
  double max_box_area = 0.5;      ///< Boxes larger than this share of the frame are dropped.
};

/// Everything the Tracker facade owns.
struct TrackerConfig {
  EstimatorConfig ego;
  CompensationConfig compensation;
  ParticleFilterConfig filter;
  ClusterConfig cluster;
  TrackManagerConfig tracks;
  /// Take no ego-motion features inside the boxes of the confirmed tracks of the previous
  /// frame (each grown by `exclude_margin` of its size on every side): a large moving object
  /// then cannot pull the camera's warp onto itself (EgoMotionEstimator::set_excluded_regions).
  /// Off by default: on DAVIS it helps where the track box is right (car-shadow) and hurts
  /// where it is too big (scooter-black), docs/tracking.md.
  bool exclude_tracked = false;
  double exclude_margin = 0.1;
  int threads = 0;  ///< 0 = all cores (TBB's default); results do not depend on it.
};

/// Scoring against ground truth (docs/evaluation.md has every definition).
struct EvaluationConfig {
  double iou = 0.5;      ///< Match when IoU >= iou (precision/recall, CLEAR MOT, IDF1).
  double omega_b = 0.5;  ///< Seed 000 TP: overlap > omega_b of the detections' area...
  double omega_g = 0.5;  ///< ... and > omega_g of the GT box area.
  /// Ground-truth classes that are scored (MOTChallenge column 8; 1 = pedestrian). Other
  /// classes, and rows with confidence 0, are ignore regions.
  std::vector<int> classes{1};
};

/// Colour maps the renderer can use (OpenCV's cv::COLORMAP_* of the same name).
enum class ColorMapKind : std::uint8_t { Turbo, Inferno, Viridis, Magma, Plasma, Jet, Hot, Bone };
[[nodiscard]] std::string_view to_string(ColorMapKind kind);
/// Inverse of to_string ("turbo", "inferno", ...); throws ConfigError naming the value.
[[nodiscard]] ColorMapKind parse_color_map(std::string_view name);

/// The overlay video / PNG renderer (render.hpp). Sizes are in output (render) pixels.
struct RenderConfig {
  /// Three labelled panels side by side (uncompensated difference, compensated difference,
  /// particles), so the output is 3x as wide; false: the particle overlay alone.
  bool panels = false;
  /// Scale of the frame before drawing; 0 = automatic: 2 for frames narrower than
  /// `upscale_below` pixels, halved until the width is at most `downscale_above` for large
  /// frames, else 1. Text and dots are drawn at output resolution, so a 320x240 input still
  /// gets readable labels and a 1920x1080 one does not make a 5760-pixel-wide panel video.
  double scale = 0.0;
  int upscale_below = 480;        ///< Automatic scale: frames narrower than this are doubled.
  int downscale_above = 1280;     ///< Automatic scale: frames wider are halved (0 = never).
  int particle_radius = 2;        ///< Dot radius in output pixels (0 = one pixel).
  int max_particles = 5000;       ///< Draw at most this many (an even subsample beyond).
  ColorMapKind particle_colormap = ColorMapKind::Turbo;  ///< Weight colours, low -> high.
  ColorMapKind diff_colormap = ColorMapKind::Inferno;    ///< Difference panels (0 = black).
  /// Difference values at or above this are drawn at the top of the colour map; the
  /// compensated difference is mostly small, so a full [0, 1] scale would look black.
  double diff_display_max = 0.25;
  /// Particle weights are coloured on a log scale spanning this many decades below the
  /// frame's largest weight (weights lower than that get the lowest colour).
  double weight_decades = 2.0;
  double frame_brightness = 0.65; ///< Multiplier on the frame under the overlay, so dots stand out.
  int trail_length = 20;          ///< Recent track centres drawn as a trail (0 = none).
  double font_scale = 0.5;        ///< cv::putText scale for a 640-pixel-wide panel; grows with width.
  bool draw_tentative = false;    ///< Also draw tentative tracks (thin, grey, no id label).
  bool draw_clusters = true;      ///< Draw each cluster's 2-sigma covariance ellipse.
};

/// Mixed-flow method of the stereo path (residual_flow.hpp).
enum class FlowMethod : std::uint8_t {
  DisUltrafast,  ///< cv::DISOpticalFlow, PRESET_ULTRAFAST.
  DisFast,       ///< cv::DISOpticalFlow, PRESET_FAST.
  DisMedium,     ///< cv::DISOpticalFlow, PRESET_MEDIUM (default).
  Farneback,     ///< cv::calcOpticalFlowFarneback (polynomial expansion).
};
[[nodiscard]] std::string_view to_string(FlowMethod method);
/// "dis-ultrafast", "dis-fast", "dis-medium" or "farneback"; throws ConfigError naming the value otherwise.
[[nodiscard]] FlowMethod parse_flow_method(std::string_view name);

/// Seed 002's stereo-motion fusion (stereo.hpp, stereo_odometry.hpp, residual_flow.hpp):
/// SGBM disparity, mixed flow between consecutive left frames, visual odometry (V, W) from
/// Eq. 7 over Harris corners, the residual flow as motion evidence, and seed 002's boxes.
struct StereoConfig {
  // -- Disparity: cv::StereoSGBM on the rectified pair (minDisparity 0).
  /// Disparity search range, pixels; rounded up to a multiple of 16 (SGBM's requirement).
  int num_disparities = 64;
  int block_size = 5;              ///< SGBM matching block side, pixels (odd).
  int uniqueness = 10;             ///< SGBM uniqueness ratio, percent.
  int speckle_window = 100;        ///< SGBM speckle filter region size (0 = off).
  int speckle_range = 2;           ///< SGBM speckle filter disparity range (x16 internally).
  int disp12_max_diff = 1;         ///< SGBM left-right check tolerance, pixels (-1 = off).
  bool three_way = true;           ///< cv::StereoSGBM::MODE_SGBM_3WAY (else MODE_SGBM).
  /// Disparities below this are invalid (depth too uncertain; also marks no-match), pixels.
  double min_disparity = 0.5;
  // -- Mixed flow between consecutive left frames (current -> previous).
  FlowMethod flow = FlowMethod::DisMedium;
  /// Measure the dense flow between the current frame and the previous one warped by the
  /// predicted ego flow (so the background barely moves and the flow is the residual itself),
  /// with the odometry on Lucas-Kanade tracks of its corners. false: seed 002's order, the
  /// dense mixed flow first, the odometry sampling it, residual = mixed - ego.
  bool compensated_flow = true;
  // -- Visual odometry (seed 002 2.4): Harris corners with valid depth.
  int vo_corners = 400;            ///< Harris corners detected in the current left frame.
  double vo_quality = 0.005;       ///< goodFeaturesToTrack quality level (Harris, k = 0.04).
  double vo_min_distance = 8.0;    ///< Minimum corner spacing, pixels.
  int vo_klt_window = 21;          ///< compensated_flow: Lucas-Kanade window side, pixels.
  int vo_klt_levels = 3;           ///< compensated_flow: pyramid levels above the base.
  double vo_max_fb_error = 1.0;    ///< compensated_flow: forward-backward LK check, pixels.
  /// Use only corners on the ground plane (seed 002's height constraint, Eq. 8): camera
  /// coordinate Y within ground_tolerance of the ground height at that depth.
  bool vo_ground_only = false;
  /// Draw the RANSAC samples from the ground points only (when at least 6), counting inliers
  /// over all corners: seed 002's static-point choice for the hypothesis, every static corner
  /// for the fit.
  bool vo_ground_seed = true;
  double camera_height = 1.5;      ///< Camera height above the ground, metres (ground points).
  double camera_tilt_deg = 0.0;    ///< Downward tilt of the optical axis, degrees (ground points).
  double ground_tolerance = 0.25;  ///< Height band of ground points, metres (ground points).
  /// Solve Eq. 7 with the matched position x' in the depth-change terms (first-order in
  /// rotation, exact in translation) instead of the literal instantaneous model (x' = x).
  bool vo_discrete = true;
  double vo_threshold = 1.5;       ///< RANSAC inlier threshold on the flow residual, pixels.
  int vo_iterations = 300;         ///< RANSAC iterations over 3-point (6-equation) samples.
  /// Refine the rigid motion on the inliers with cv::solvePnPRefineLM (exact rotation).
  bool vo_refine = true;
  int vo_min_points = 12;          ///< Fewer inlier corners: the motion is not ok.
  /// A smaller share of the points as inliers: the motion is not ok (a large moving object
  /// won the vote; measured on the 3-D scenes, such frames had 13-19 % inliers).
  double vo_min_inlier_share = 0.25;
  unsigned vo_seed = 1;            ///< RANSAC random seed.
  // -- Residual flow -> MotionEvidence.
  /// Residual magnitudes are divided by their predicted standard deviation (flow noise plus
  /// the disparity noise carried through the translation term) before scaling; false: raw px.
  bool residual_normalize = true;
  double flow_sigma = 0.5;         ///< Assumed std of the mixed flow, pixels (normalize).
  double disparity_sigma = 0.25;   ///< Assumed std of the disparity, pixels (normalize).
  /// Evidence = clamp((r - residual_floor) / residual_scale, 0, 1), r the residual magnitude
  /// (in sigmas when residual_normalize, else pixels).
  double residual_floor = 2.0;
  double residual_scale = 6.0;
  int margin = 4;                  ///< Pixels this close to the border are invalid.
  /// Seed 002 computes on edges only: pixels whose mean horizontal gradient (|Sobel x| of the
  /// current frame over 5x5, grey levels per pixel) is below this are invalid, since the
  /// disparity (found along rows) is not determined on surfaces without texture along x. 0 = off.
  double min_texture = 4.0;
  // -- Seed 002's own segmentation of the residual flow into boxes (2.5).
  double seg_min_threshold = 3.0;  ///< Lower bound of the Otsu threshold (the residual's units).
  int seg_close = 5;               ///< Side of the closing before connected components (0 = off).
  int seg_min_area = 80;           ///< Components with fewer pixels are dropped.
  int seg_min_side = 8;            ///< Boxes narrower or lower than this are dropped, pixels.
  double seg_max_box_area = 0.5;   ///< Boxes larger than this share of the frame are dropped.
};

/// Throws ConfigError naming the first bad key.
void validate(const FeatureConfig& c);
void validate(const EstimatorConfig& c);
void validate(const CompensationConfig& c);
void validate(const ParticleFilterConfig& c);
void validate(const ClusterConfig& c);
void validate(const TrackManagerConfig& c);
void validate(const DetectionConfig& c);
void validate(const TrackerConfig& c);
void validate(const EvaluationConfig& c);
void validate(const RenderConfig& c);
void validate(const StereoConfig& c);

}  // namespace egotrack
