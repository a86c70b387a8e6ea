#pragma once
/// @file evidence/config.hpp
/// Settings of the motion evidence: the ego-compensated difference, and Thoduka et al.'s
/// threshold detector over it, with the description of their keys (core/config_keys.hpp).

#include <array>
#include <cstdint>
#include <string_view>
#include <utility>

#include "egotrack/core/config_keys.hpp"
#include "egotrack/core/enum_names.hpp"
#include "egotrack/evidence/dense_flow.hpp"

namespace egotrack {

/// The compensated difference (MotionEvidence).
struct CompensationConfig {
  static constexpr std::string_view key_path = "compensation";
  int margin = 4;  ///< Shrink the valid region R by this many pixels.
  int blur = 3;  ///< Gaussian blur kernel side applied before differencing (0 = off).
  double noise_floor = 0.04;  ///< Differences below this (in [0,1]) are set to 0.
  /// Parallax and sub-pixel misregistration light up strong gradients of the warped frame:
  /// d' = d * g0 / (g0 + |grad|). 20 raised DAVIS recall and precision and most generated
  /// sequences' F1 (docs/tracking.md, "Parallax residue").
  double gradient_suppression = 20.0;  ///< g0, grey levels per pixel; 0 = off.
  bool keep_raw_diff = true;  ///< Also compute the uncompensated difference (for panels).
};

template <class Keys>
void describe(Keys& k, CompensationConfig& c) {
  k(c.margin, "margin", "Shrink the valid region R by this many pixels.", in(0, 1000));
  k(c.blur, "blur", "Gaussian blur kernel side applied before differencing (0 = off).", in(3, 31).odd().or_zero());
  k(c.noise_floor, "noise_floor", "Differences below this (in [0, 1]) are set to 0.", in_closed_open(0, 1));
  k(c.gradient_suppression, "gradient_suppression",
    "Damp differences at strong gradients of the warped frame: d * g0 / (g0 + |grad|) with g0 this value (0 = off).",
    non_negative());
  k(c.keep_raw_diff, "keep_raw_diff", "Also compute the uncompensated difference (for panels).");
}

/// The mono residual-flow evidence (flow_evidence.hpp): dense DIS flow from the ego-warped
/// previous frame to the current one, its magnitude against the flow's own noise level, where
/// the flow is reliable. A rigidly moving body has residual flow over its whole surface, where
/// the difference lights only its edges (NOTES.md: 72-92 % of object pixels against 19-40 %).
struct FlowEvidenceConfig {
  static constexpr std::string_view key_path = "evidence.flow";
  DisPreset preset = DisPreset::Ultrafast;  ///< DIS preset (time against refinement).
  /// The presets stop at pyramid level 2 (fast, ultrafast): a quarter of the frame's
  /// resolution, which smears a 30 px object's flow over its surroundings.
  int finest_scale = -1;  ///< Finest DIS pyramid level (0 = full resolution); -1 = the preset's.
  double noise_quantile = 0.5;  ///< Quantile of |flow| over R taken as the registration noise.
  double noise_factor = 2.0;  ///< Flow counts above noise_factor * that noise (at least min_noise).
  double min_noise = 0.25;  ///< Lowest noise level, pixels (a perfect registration still has DIS noise).
  double scale = 1.0;  ///< Evidence = e / (e + scale), e the flow above the noise, pixels.
  bool check_consistency = true;  ///< Drop pixels whose forward-backward error is too large.
  double consistency = 1.0;  ///< Largest forward-backward error, pixels, ...
  double consistency_relative = 0.5;  ///< ... plus this share of |flow|.
  double min_texture = 1.0;  ///< Mean gradient over a DIS patch, grey levels per pixel; below: unreliable.
  int texture_window = 8;  ///< Side of the patch the texture is averaged over, pixels.
};

template <class Keys>
void describe(Keys& k, FlowEvidenceConfig& c) {
  k(c.preset, "preset", "DIS preset of the dense flow (ultrafast, fast, medium).");
  k(c.finest_scale, "finest_scale", "Finest DIS pyramid level, 0 = full resolution; -1 = the preset's (2, or 1 for medium).",
    in(-1, 6));
  k(c.noise_quantile, "noise_quantile", "Quantile of |flow| over the valid region taken as the registration noise.",
    in_open(0, 1));
  k(c.noise_factor, "noise_factor", "Flow counts only above this multiple of that noise level.", in(1, 20));
  k(c.min_noise, "min_noise", "Lowest noise level, pixels.", in(0.01, 10));
  k(c.scale, "scale", "Evidence = e / (e + scale) with e the flow above the noise, pixels.", in(0.05, 50));
  k(c.check_consistency, "check_consistency", "Drop pixels whose forward-backward flow error is too large (costs a second flow).");
  k(c.consistency, "consistency", "Largest forward-backward error, pixels (plus consistency_relative * |flow|).",
    in(0.05, 50));
  k(c.consistency_relative, "consistency_relative", "Share of |flow| added to the forward-backward tolerance.", in(0, 5));
  k(c.min_texture, "min_texture",
    "Mean gradient over a texture_window patch below which the flow is unreliable, grey levels per pixel (0 = off).",
    in(0, 255));
  k(c.texture_window, "texture_window", "Side of the patch the texture is averaged over, pixels.", in(1, 64));
}

/// The compensated background model (background_evidence.hpp), after fastMCD (Yi et al.,
/// CVPRW 2013): per grid cell a dual-mode single Gaussian (apparent and candidate mean,
/// variance, age), carried to each frame by its ego-motion. A body that moves as one piece
/// differs from the background that was there before over its whole surface, not only at
/// its edges; the age cap limits how fast a slow or stopped object is absorbed.
struct BackgroundEvidenceConfig {
  static constexpr std::string_view key_path = "evidence.background";
  /// fastMCD's 4 x 4 cells with its largest-deviation variance made the model blind to a
  /// body of 30 grey levels' contrast on a textured scene (tests/evidence: std ~21 grey
  /// levels, body filled 0.39 against 0.74 per pixel); 1 keeps a model per pixel.
  int cell = 1;  ///< Side of a model cell, pixels (fastMCD: 4).
  int max_age = 30;  ///< Age cap, frames: a cell's model adapts at least at 1 / (max_age + 1) per frame.
  int min_age = 2;  ///< Cells with a younger apparent model (newly seen) give no evidence, frames.
  double match_sigma = 1.5;  ///< A cell's mean matches a model within this many of its standard deviations.
  double detect_sigma = 2.0;  ///< Pixels count only beyond this many standard deviations of the apparent model.
  double scale = 2.0;  ///< Evidence = e / (e + scale), e the distance beyond detect_sigma, standard deviations.
  double init_std = 20.0;  ///< Standard deviation of a fresh model, grey levels.
  double min_std = 4.0;  ///< Lowest standard deviation of a model (sensor noise), grey levels.
};

template <class Keys>
void describe(Keys& k, BackgroundEvidenceConfig& c) {
  k(c.cell, "cell", "Side of a background-model cell, pixels.", in(1, 64));
  k(c.max_age, "max_age", "Age cap of a cell's model, frames: it adapts by at least 1 / (max_age + 1) per frame.",
    in(1, 10000));
  k(c.min_age, "min_age", "Cells whose apparent model is younger than this (newly seen) give no evidence, frames.",
    in(1, 10000));
  k.rule(c.min_age <= c.max_age, "min_age", "not exceed {max_age}");
  k(c.match_sigma, "match_sigma", "A cell's mean matches a model within this many of its standard deviations.",
    in(0.1, 20));
  k(c.detect_sigma, "detect_sigma", "Pixels give evidence only beyond this many standard deviations of the apparent model.",
    in(0, 20));
  k(c.scale, "scale", "Evidence = e / (e + scale) with e the distance beyond detect_sigma, standard deviations.",
    in(0.05, 50));
  k(c.init_std, "init_std", "Standard deviation of a fresh cell model, grey levels.", in(0.5, 128));
  k(c.min_std, "min_std", "Lowest standard deviation of a cell model (sensor noise), grey levels.", in(0.1, 128));
  k.rule(c.min_std <= c.init_std, "min_std", "not exceed {init_std}");
}

/// The epipolar residual-flow evidence (evidence/epipolar_evidence.hpp): how far each pixel's
/// dense flow lands from where a static point could go (its epipolar line, between the image
/// of infinite depth and that of the nearest plausible depth, Kundu et al. 2009).
struct EpipolarEvidenceConfig {
  static constexpr std::string_view key_path = "evidence.epipolar";
  /// DIS preset of the dense flow. MEDIUM: FAST's coarser flow smooths a walker's own motion
  /// into the background's (docs/parallax.md, evidence separation: AUC 0.54-0.75 -> 0.77-0.89).
  DisPreset flow = DisPreset::Medium;
  /// Spacing of DIS's 8 x 8 patches, pixels; 0 = the preset's (MEDIUM 3, FAST 4). 4 with
  /// MEDIUM: the evidence's two flows ~24% fewer instructions, AUC 0.004 lower on average
  /// (docs/parallax.md, "Speed", session 9), so not the default.
  int flow_stride = 0;
  double flow_noise = 0.5;  ///< Distances up to this are flow noise (no evidence), pixels.
  double saturation = 2.0;  ///< Distance beyond the noise at which the evidence reaches 1, pixels.
  double fb_tolerance = 1.0;  ///< Forward-backward flow disagreement above this: unreliable, pixels.
  /// Dense flow errs more where it is large (near surfaces, occlusion edges): this share of
  /// the flow's parallax part (its distance from the infinite-depth image) adds to flow_noise.
  double relative_noise = 0.15;
  /// A patch's flow is as certain as its weakest gradient: the error of a patch alignment
  /// grows as the image noise over the gradient (and along an edge, the aperture problem,
  /// without bound). This many grey levels over the patch's weakest-direction RMS gradient
  /// (grey levels per pixel, structure tensor) add to flow_noise, pixels: weakly textured
  /// ground and kerb edges carry less evidence. 0 = off. 0.3: twice the error of an 8 x 8
  /// patch's alignment, sigma_I / sqrt(64) per unit gradient, for image noise sigma_I of
  /// 1.2 grey levels (8-bit quantisation and interpolation).
  double texture_noise = 0.3;
  int texture_window = 8;  ///< Side of the patch for texture_noise (DIS FAST's patch), pixels.
  /// A static point seen below the horizon is no farther than the ground along its ray (it
  /// stands on it or in front of it): with the ground fitted to the background matches
  /// (fit_ground_plane), that depth times 1 + ground_margin bounds the far end of the static
  /// range, so an object that stands on the ground and moves as a farther point would
  /// (along its epipolar line, with the camera) is seen.
  bool ground_bound = true;
  double ground_margin = 0.3;  ///< Relative slack of the ground bound (slopes, the fit's error).
  /// With the ground: a static thing stands on it (or on something that does), so it is no
  /// nearer than the first pixel below it (same column) that moves as visible ground does,
  /// divided by 1 + ground_margin: an object that moves as a nearer point would is seen
  /// (overhangs lower than the camera would be flagged too).
  bool support_bound = true;
  /// Parked cars pass 0.7 m beside a car's camera: nearer than 1 m is common in a street.
  double min_depth = 0.5;  ///< Nearest plausible static depth with a metric (IMU) translation, metres.
  double min_depth_steps = 5.0;  ///< The same without a metric translation, in camera steps.
  int margin = 4;  ///< Border of the valid region, pixels.
  /// With intrinsics: over frames t-2, t-1, t a static point's depth at t-1, triangulated from
  /// the last pair (its flow and motion), predicts where it lands in t; an object that moves
  /// along its epipolar line within the static range but not as a point of constant depth
  /// would (its implied depth changes) lands elsewhere. The pairs' translations are scaled to
  /// each other by the background's median depth ratio. Off: the two-frame tests only.
  bool three_frame = false;
  /// The longer temporal baseline: with intrinsics, the flow and the geometry of the pair
  /// (t-k, t) instead of (t-1, t), so that a slow object's own motion accumulates over k
  /// frames while a static point stays on its pair's epipolar segment at any depth. k is the
  /// most frames back, up to this, over which the background's displacement (the estimator's
  /// median match displacement, summed over the pairs) stays within baseline_max_shift.
  /// 1 = consecutive frames only.
  int baseline_frames = 1;
  /// Most background displacement over the k-frame pair, pixels: bounds k so that the pair
  /// still overlaps and its dense flow stays reliable (DIS starts at a coarse pyramid level,
  /// but appearance change and occlusion grow with the displacement).
  double baseline_max_shift = 16.0;
};

template <class Keys>
void describe(Keys& k, EpipolarEvidenceConfig& c) {
  k(c.flow, "flow", "DIS preset of the dense flow between consecutive frames.");
  k(c.flow_stride, "flow_stride",
    "Spacing of the dense flow's 8 x 8 patches, pixels (0 = the preset's: medium 3, fast and ultrafast 4); wider is "
    "cheaper and coarser.",
    in(1, 8).or_zero());
  k(c.flow_noise, "flow_noise", "Distances from the static range up to this are flow noise (no evidence), pixels.",
    in(0.05, 10));
  k(c.saturation, "saturation", "Distance beyond flow_noise at which the evidence reaches 1, pixels.", in(0.1, 50));
  k(c.fb_tolerance, "fb_tolerance",
    "Pixels whose forward and backward flow disagree by more than this carry no evidence, pixels.", in(0.1, 20));
  k(c.relative_noise, "relative_noise",
    "Share of a pixel's parallax flow (its distance from the infinite-depth image) added to flow_noise: dense flow "
    "errs more where it is large.",
    in(0, 1));
  k(c.texture_noise, "texture_noise",
    "Grey levels over a patch's weakest-direction RMS gradient (grey levels per pixel) added to flow_noise, pixels: "
    "flow is uncertain where the texture is weak or one-dimensional (0 = off).",
    in(0, 50));
  k(c.texture_window, "texture_window", "Side of the patch texture_noise measures the gradient over, pixels.", in(2, 32));
  k(c.ground_bound, "ground_bound",
    "With intrinsics: a static point below the horizon is no farther than the ground (fitted to the background "
    "matches) along its ray, which bounds the far end of its static range.");
  k(c.support_bound, "support_bound",
    "With the ground bound: a static point is no nearer than the first visible ground below it in its column (it "
    "stands on it), which bounds the near end of its static range.");
  k(c.ground_margin, "ground_margin", "Relative slack of the ground bound (slopes, the fit's error).", in(0, 10));
  k(c.min_depth, "min_depth",
    "Nearest plausible depth of a static point when the translation is metric (IMU), metres: bounds its flow along "
    "the epipolar line.",
    in(0.1, 1000));
  k(c.min_depth_steps, "min_depth_steps",
    "Nearest plausible depth of a static point without a metric translation, in lengths of the camera's step.",
    in(1, 10000));
  k(c.margin, "margin", "Border of the valid region, pixels.", in(0, 64));
  k(c.three_frame, "three_frame",
    "With intrinsics: also test over three frames that a static point's depth from the last pair predicts where it "
    "lands now (sees motion along the epipolar line that changes the implied depth).");
  k(c.baseline_frames, "baseline_frames",
    "With intrinsics: compare frame t with frame t-k, k up to this (1 = consecutive frames), so that a slow "
    "object's own motion accumulates while the static world stays explained by the pair's epipolar geometry.",
    in(1, 8));
  k(c.baseline_max_shift, "baseline_max_shift",
    "Most median background displacement over the k-frame pair, pixels: bounds k so that the pair overlaps and "
    "its dense flow stays reliable.",
    in(1, 64));
}

/// Where the threshold detector's edge mask finds its straight edges.
enum class EdgeMaskSource : std::uint8_t {
  Frame,      ///< Canny on the current frame, kept where the warped previous frame has an edge
              ///< too (within edge_band): scene edges that misregistration lights up.
  Threshold,  ///< Thoduka et al.'s literal variant: the thresholded difference's own blobs.
};
template <>
struct EnumNames<EdgeMaskSource> {
  static constexpr std::string_view what = "detection.edge_source";
  static constexpr std::array<std::pair<EdgeMaskSource, std::string_view>, 2> names{
      {{EdgeMaskSource::Frame, "frame"}, {EdgeMaskSource::Threshold, "threshold"}}};
};

/// Thoduka et al.'s threshold detection (seed 000, 3.II) over the compensated difference:
/// threshold, edge mask, morphology, clustering into blobs, boxes filtered by size and fill.
struct DetectionConfig {
  static constexpr std::string_view key_path = "detection";
  /// The quantile is read from a histogram of I_d (no pixel sort).
  double threshold = 0.06;  ///< Lowest foreground threshold on I_d.
  double quantile = 0.9;  ///< Quantile of I_d over R for the noise level.
  double noise_factor = 2.0;  ///< Foreground above noise_factor * that quantile.
  /// Not in Thoduka et al.: a shift-tolerant gate against misregistration. A pixel is
  /// "unexplained" when cur lies outside the range the warped previous frame takes over
  /// shifts of up to this much (linear between a pixel and its 8 neighbours) and that frame
  /// outside the same range of cur. Needs MotionEvidence::warped_prev (else skipped).
  double shift_tolerance = 1.0;  ///< Pixels, in [0, 1]; 0 = gate off.
  double gate_min_share = 0.1;  ///< Share of unexplained pixels a blob needs.
  int gate_blur = 3;  ///< Must match compensation.blur; 0 = none.
  bool edge_mask = true;  ///< Mask out straight edges (registration errors).
  EdgeMaskSource edge_source = EdgeMaskSource::Threshold;  ///< Where straight edges are found.
  double canny_low = 40.0;  ///< Canny hysteresis thresholds (grey levels).
  double canny_high = 120.0;  ///< Canny high threshold (grey levels).
  double edge_aspect = 6.0;  ///< Long / short side of a straight edge.
  int edge_min_length = 20;  ///< Segments whose oriented rectangle is shorter are kept.
  int edge_band = 3;  ///< Half-width added around a straight edge's rectangle, px.
  int close_size = 5;  ///< Side of the closing that joins broken lines (0 = off).
  int open_size = 0;  ///< Side of an opening after it that drops speckle (0 = off).
  int cluster_distance = 9;  ///< (Euclidean clustering by dilation and connected components.)
  int min_pixels = 40;  ///< Blobs with fewer foreground pixels are dropped.
  int min_box_side = 6;  ///< Boxes narrower or lower than this are dropped, px.
  double min_fill = 0.15;  ///< Boxes whose foreground share is below this are dropped.
  double max_box_area = 0.5;  ///< Boxes larger than this share of the frame are dropped.
};

template <class Keys>
void describe(Keys& k, DetectionConfig& c) {
  k(c.threshold, "threshold", "Foreground is I_d > max(threshold, noise_factor * quantile of I_d over R).",
    in_open(0, 1));
  k(c.quantile, "quantile", "Quantile of I_d over R that sets the noise level (read from a histogram).", share());
  k(c.noise_factor, "noise_factor", "Multiple of that quantile a foreground pixel must exceed.", non_negative());
  k(c.shift_tolerance, "shift_tolerance",
    "A pixel is unexplained when no shift of up to this many pixels (0-1) explains it, cur vs warped prev both ways; 0 = "
    "gate off.",
    share());
  k(c.gate_min_share, "gate_min_share", "Blobs with a smaller share of unexplained pixels are dropped (residue).", share());
  k(c.gate_blur, "gate_blur",
    "Gaussian blur side applied to the current frame before that gate; must match compensation.blur (0 = none).",
    in(3, 31).odd().or_zero());
  k(c.edge_mask, "edge_mask", "Mask out straight edges (registration errors).");
  k(c.edge_source, "edge_source",
    "Where straight edges are found: Canny on the frame, or the thresholded difference (Thoduka et al.'s literal "
    "variant).");
  k(c.canny_low, "canny_low", "Canny hysteresis low threshold, grey levels.", non_negative());
  k(c.canny_high, "canny_high", "Canny hysteresis high threshold, grey levels.");
  k.rule(c.canny_high >= c.canny_low, "canny_high", "not be below {canny_low}");
  k(c.edge_aspect, "edge_aspect", "A segment whose oriented rectangle has long / short side at least this is a straight edge.",
    at_least(1));
  k(c.edge_min_length, "edge_min_length", "Segments whose oriented rectangle is shorter than this are kept, pixels.",
    at_least(2).scales());
  k(c.edge_band, "edge_band", "Half-width added around a straight edge's rectangle, pixels.", in(0, 50).scales());
  k(c.close_size, "close_size", "Side of the closing that joins broken lines (0 = off).", in(0, 31));
  k(c.open_size, "open_size", "Side of the opening after it that drops speckle (0 = off).", in(0, 31));
  k(c.cluster_distance, "cluster_distance", "Foreground pixels closer than this end up in one blob, pixels.",
    in(1, 100).scales());
  k(c.min_pixels, "min_pixels", "Blobs with fewer foreground pixels are dropped.", at_least(1).scales_as_area());
  k(c.min_box_side, "min_box_side", "Boxes narrower or lower than this are dropped, pixels.", at_least(1).scales());
  k(c.min_fill, "min_fill", "Boxes whose foreground share is below this are dropped.", share());
  k(c.max_box_area, "max_box_area", "Boxes larger than this share of the frame are dropped.", in_open_closed(0, 1));
}

/// Throw ConfigError naming the first bad key.
void validate(const CompensationConfig& c);
void validate(const EpipolarEvidenceConfig& c);
void validate(const DetectionConfig& c);
void validate(const FlowEvidenceConfig& c);
void validate(const BackgroundEvidenceConfig& c);

}  // namespace egotrack
