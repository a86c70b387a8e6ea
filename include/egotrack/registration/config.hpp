#pragma once
/// @file registration/config.hpp
/// Settings of ego-motion estimation: where correspondences come from, which estimator
/// fits the warp, and each estimator's own settings, with the description of their keys
/// (core/config_keys.hpp) and validate().

#include <array>
#include <cstdint>
#include <string_view>
#include <utility>

#include "egotrack/core/config_keys.hpp"
#include "egotrack/core/enum_names.hpp"
#include "egotrack/core/types.hpp"

namespace egotrack {

/// Where correspondences come from.
enum class FeatureKind : std::uint8_t {
  Klt,  ///< goodFeaturesToTrack + pyramidal Lucas-Kanade (Jung & Sukhatme's choice; default).
  Orb,  ///< ORB descriptors, brute-force Hamming matching with a cross check.
  Sift  ///< SIFT descriptors (features2d in OpenCV 4.6), L2 matching with a ratio test.
};
template <>
struct EnumNames<FeatureKind> {
  static constexpr std::string_view what = "features";
  static constexpr std::array<std::pair<FeatureKind, std::string_view>, 3> names{
      {{FeatureKind::Klt, "klt"}, {FeatureKind::Orb, "orb"}, {FeatureKind::Sift, "sift"}}};
};

/// Which estimator turns correspondences (or images) into an EgoMotion.
enum class EstimatorKind : std::uint8_t { TwoPass, ThreeBest, Ransac, FourierMellin, Epipolar, Hybrid };
template <>
struct EnumNames<EstimatorKind> {
  static constexpr std::string_view what = "estimator";
  static constexpr std::array<std::pair<EstimatorKind, std::string_view>, 6> names{
      {{EstimatorKind::TwoPass, "two-pass"},
       {EstimatorKind::ThreeBest, "three-best"},
       {EstimatorKind::Ransac, "ransac"},
       {EstimatorKind::FourierMellin, "fourier-mellin"},
       {EstimatorKind::Epipolar, "epipolar"},
       {EstimatorKind::Hybrid, "hybrid"}}};
};

/// Correspondence extraction (KLT tracking or descriptor matching).
struct FeatureConfig {
  static constexpr std::string_view key_path = "ego.features";
  FeatureKind kind = FeatureKind::Klt;
  /// KLT defaults (200 corners found at half resolution, window 11) cost ~1.5 ms per 320x240
  /// pair at the accuracy of 300 / full resolution / 21 on generated sequences
  /// (docs/registration.md).
  int max_features = 200;  ///< Corners (KLT) or keypoints (ORB/SIFT) per frame.
  double quality_level = 0.01;  ///< goodFeaturesToTrack quality level.
  double min_distance = 8.0;  ///< Minimum corner spacing, pixels.
  int klt_window = 11;  ///< Lucas-Kanade window side, pixels.
  int klt_levels = 3;  ///< Pyramid levels above the base image.
  double max_fb_error = 1.0;  ///< Forward-backward LK check: drop tracks that err more, px.
  /// goodFeaturesToTrack on pyramid level 1 is about 3x cheaper than on the full image;
  /// corners are scaled back to full resolution, where LK tracks them.
  int detect_level = 1;  ///< Pyramid level of the corner search; at most klt_levels.
  int klt_iterations = 30;  ///< (LK's epsilon is 0.01 px.)
  /// So a large textured object cannot take most of the corners and with them the fit. 4
  /// raised DAVIS recall at full size from 0.527 to 0.618 and FBMS bear02's from 0.579 to
  /// 0.789, the generated sequences unchanged (docs/tracking.md, "Choosing the defaults").
  int grid = 4;  ///< grid x grid cells; 0 or 1 = off.
  double ratio = 0.8;  ///< Lowe ratio test for SIFT.
  int min_correspondences = 12;  ///< Fewer than this: EgoMotion::ok = false.
  /// An exact fit of the model's minimal sample (3 points for an affine) always "succeeds",
  /// even on pure noise (rms 1e-14); a believable fit has more support than that.
  int min_inliers = 0;  ///< Fewer inliers: not ok; 0 = three times the model's minimal sample.
  double min_inlier_share = 0.15;  ///< Inliers / correspondences below this: not ok.
};

template <class Keys>
void describe(Keys& k, FeatureConfig& c) {
  k(c.kind, "kind", "Where correspondences come from: KLT corners + pyramidal LK, ORB or SIFT matching.");
  k(c.max_features, "max_features", "Corners (KLT) or keypoints (ORB/SIFT) per frame.", in(8, 100000));
  k(c.quality_level, "quality_level", "goodFeaturesToTrack quality level, in (0, 1).", in_open(0, 1));
  k(c.min_distance, "min_distance", "Minimum corner spacing, pixels.", in(0, 10000));
  k(c.klt_window, "klt_window", "Lucas-Kanade window side, pixels (odd).", in(3, 101).odd());
  k(c.klt_levels, "klt_levels", "Pyramid levels above the base image.", in(0, 8));
  k(c.max_fb_error, "max_fb_error", "Forward-backward LK check: drop tracks that err more, pixels.", positive());
  k(c.detect_level, "detect_level",
    "Pyramid level goodFeaturesToTrack runs on (0 = full resolution, 1 = half); at most klt_levels.", at_least(0));
  k.rule(c.detect_level <= c.klt_levels, "detect_level", "not exceed {klt_levels}");
  k(c.klt_iterations, "klt_iterations", "Lucas-Kanade iterations per pyramid level.", at_least(1));
  k(c.grid, "grid",
    "Spread KLT corners over a grid x grid partition (each cell takes at most max_features / grid^2 first); 0 = off.",
    in(0, 32));
  k(c.ratio, "ratio", "Lowe ratio test for SIFT matching.", in_open_closed(0, 1));
  k(c.min_correspondences, "min_correspondences", "Fewer correspondences than this: the ego-motion is not ok.",
    at_least(3));
  k(c.min_inliers, "min_inliers",
    "A fit with fewer inliers is not ok; 0 = three times the warp model's minimal sample (at least one more than it).",
    in(0, 100000));
  k(c.min_inlier_share, "min_inlier_share", "A fit whose inliers are a smaller share of the correspondences is not ok.",
    share());
}

/// Jung & Sukhatme's two-pass (iterated) least squares (seed 001, 3.1.3).
struct TwoPassConfig {
  static constexpr std::string_view key_path = "ego.two_pass";
  /// With `robust_epsilon` the threshold of each pass is median(r) + mad_factor * 1.4826 *
  /// MAD(r) over all residuals r, clamped to [epsilon_min, epsilon] (the sweep is in
  /// docs/registration.md).
  double epsilon = 2.0;  ///< Inlier threshold (the cap of the robust one), pixels.
  bool robust_epsilon = true;  ///< Per-pass threshold from the residuals' MAD.
  double mad_factor = 3.0;  ///< MADs above the median.
  double epsilon_min = 0.5;  ///< Floor of the robust threshold, pixels.
  /// Two passes are Jung & Sukhatme's minimum; iterate until the inlier set stops changing.
  int max_passes = 5;  ///< At least 2.
  /// Least-trimmed-squares concentration before thresholding, so that a T0 pulled off by
  /// moving objects does not lock the inlier set (docs/registration.md).
  double trim = 0.3;  ///< Share kept by each trimmed refit.
  int trim_passes = 3;  ///< 0 = plain Jung & Sukhatme.
  /// The passes also run from the consensus set of a RANSAC fit of the same model at this
  /// threshold (pixels), besides T0 on all correspondences, and the run more correspondences
  /// agree with wins: least squares on all points has no robustness, and large coherent
  /// objects pull it into a compromise that the trimmed refits keep (docs/registration.md
  /// "Textured movers over a weakly textured background"). 0 = T0 on all only.
  double consensus_threshold = 0.5;
  /// Of the two runs, keep the one more correspondences agree with, unless their warps differ
  /// by more than cost_gate x the common inlier threshold t (mean grid distance over the
  /// frame) and the one with the lower MSAC cost (sum of min(r^2, t^2)) is the other: a count
  /// cannot tell a warp bent onto a few more points from the one that fits the rest
  /// (docs/registration.md, "Big steps", sessions 8-9), and below the gate the choice moves
  /// the registration by less than its noise. 0 = always by cost; 1000 = always by count.
  double cost_gate = 1.0;
};

template <class Keys>
void describe(Keys& k, TwoPassConfig& c) {
  k(c.epsilon, "epsilon", "Inlier threshold |f(t+1) - T0(f(t))| < epsilon, pixels; the cap when robust_epsilon is on.",
    positive());
  k(c.robust_epsilon, "robust_epsilon",
    "Per-pass threshold median(r) + mad_factor * 1.4826 * MAD(r) over the residuals, clamped to [epsilon_min, epsilon].");
  k(c.mad_factor, "mad_factor", "Multiple of the robust residual spread used as the threshold.", positive());
  k(c.epsilon_min, "epsilon_min", "Lower bound of the robust threshold, pixels.", positive());
  k.rule(c.epsilon_min <= c.epsilon, "epsilon_min", "not exceed {epsilon}");
  k(c.max_passes, "max_passes", "Iterate until the inlier set stops changing, at most this many passes (>= 2).",
    at_least(2));
  k(c.trim, "trim",
    "Share of correspondences with the smallest residuals kept by each trimmed (LTS) refit before thresholding.",
    in_open_closed(0, 1));
  k(c.trim_passes, "trim_passes", "Trimmed refits before the Jung-Sukhatme passes (0 = plain two-pass).",
    non_negative());
  k(c.consensus_threshold, "consensus_threshold",
    "Also run the passes from the inliers of a RANSAC fit at this threshold, pixels, besides T0 on all "
    "correspondences, keeping the run more correspondences agree with; 0 = T0 on all only (plain Jung-Sukhatme).",
    in(0, 100));
  k(c.cost_gate, "cost_gate",
    "Of the two runs keep the one with the lower MSAC cost (sum of min(r^2, t^2)) instead of the one more "
    "correspondences agree with when their warps differ by more than this multiple of the inlier threshold t "
    "(mean grid distance); 0 = always by cost, 1000 = always by count.",
    in(0, 1000));
}

/// The closed-form affine from the three best matches (seed 001, 3.1.4).
struct ThreeBestConfig {
  static constexpr std::string_view key_path = "ego.three_best";
  double min_triangle_area = 0.1;  ///< Share of the frame area.
  /// Matches the triples are drawn from, best first.
  int candidates = 100;
  /// Well-spread triples tried in rank order (the worst rank smallest first); the one the most
  /// matches agree with wins, the better-ranked on a tie. 1 = the seed's first triple only:
  /// one wrong match among the best three (a repeated pattern, a moving object) then decides
  /// the warp (docs/registration.md "Three best matches").
  int triples = 500;
  /// Refit the affine by least squares on the matches that agree with the winning triple:
  /// ORB keypoints on coarse pyramid levels are off by up to ~1 px, and three of them carry
  /// that error into the warp; the refit is kept only when at least as many matches agree.
  bool refine = true;
};

template <class Keys>
void describe(Keys& k, ThreeBestConfig& c) {
  k(c.min_triangle_area, "min_triangle_area", "Reject triples whose triangle is smaller than this share of the frame area.",
    in_open(0, 0.5));
  k(c.candidates, "candidates", "Top-ranked matches searched for well-spread triples.", at_least(3));
  k(c.triples, "triples",
    "Well-spread triples tried in rank order; the one most matches agree with wins (1 = the first triple only).",
    in(1, 100000));
  k(c.refine, "refine",
    "Refit the affine by least squares on the matches that agree with the winning triple (kept when no fewer agree).");
}

/// OpenCV's RANSAC fit (estimateAffine2D / findHomography), the baseline.
struct RansacConfig {
  static constexpr std::string_view key_path = "ego.ransac";
  double threshold = 1.0;  ///< Reprojection threshold, pixels.
  int max_iters = 2000;  ///< RANSAC iterations at most.
  double confidence = 0.995;  ///< RANSAC confidence.
};

template <class Keys>
void describe(Keys& k, RansacConfig& c) {
  k(c.threshold, "threshold", "Reprojection threshold, pixels.", positive());
  k(c.max_iters, "max_iters", "Maximum RANSAC iterations.", in(1, 1000000));
  k(c.confidence, "confidence", "RANSAC confidence, in (0, 1).", in_open(0, 1));
}

/// Thoduka et al.'s Fourier-Mellin similarity registration (seed 000, 3.I).
struct FourierMellinConfig {
  static constexpr std::string_view key_path = "ego.fourier_mellin";
  double min_peak = 0.05;  ///< Phase-correlation response below this: ok = false.
  /// Unrelated frames reach min_peak by chance; their peaks stay near the noise floor.
  double min_significance = 5.0;  ///< Peak height in noise standard deviations below this: ok = false.
  int log_polar_size = 256;  ///< Side of the log-polar image.
  double high_pass = 1.0;  ///< Exponent of the Reddy-Chatterji emphasis; 0 = off.
  /// See fourier_mellin.cpp for why 0.5 (between phase and plain cross-correlation).
  double polar_whitening = 0.5;  ///< w of C / |C|^w.
  int max_work_width = 320;  ///< Wider frames are downscaled; 0 = never.
  /// The Fourier magnitude alone cannot tell theta from theta + 180 degrees.
  bool resolve_180 = true;
  /// So that a large moving object does not capture the estimate.
  int candidates = 2;
  int refine_passes = 1;  ///< 0 = off.
  int refine_grid = 4;  ///< Patches per side of the refinement grid.
  double min_texture = 2.0;  ///< Grey-level std below which a frame is blank.
};

template <class Keys>
void describe(Keys& k, FourierMellinConfig& c) {
  k(c.min_peak, "min_peak", "Phase-correlation response below this: the ego-motion is not ok.", share());
  k(c.min_significance, "min_significance",
    "Both stages' peaks must rise this many standard deviations above their correlation surface's mean (unrelated "
    "noise frames: rotation-scale 3-4.1; real pairs 6.3 and more); 0 = off.",
    non_negative());
  k(c.log_polar_size, "log_polar_size", "Side of the log-polar image, pixels.", in(32, 2048));
  k(c.high_pass, "high_pass",
    "Exponent of the Reddy-Chatterji high-pass emphasis (1 - X)(2 - X) on the Fourier magnitudes; 0 = off.",
    non_negative());
  k(c.polar_whitening, "polar_whitening",
    "Exponent w of the cross-power normalisation C / |C|^w in the log-polar correlation (1 = phase correlation, 0 = "
    "cross-correlation).",
    share());
  k(c.max_work_width, "max_work_width",
    "Wider frames are registered on a copy downscaled by an integer factor (0 = always full resolution).",
    at_least(64).or_zero());
  k(c.resolve_180, "resolve_180", "Also try rotation + 180 degrees and keep the stronger translation peak.");
  k(c.candidates, "candidates", "Rotation-scale peaks tried; the candidate that aligns most of the frame wins.", in(1, 8));
  k(c.refine_passes, "refine_passes",
    "Refinement passes: patch-grid phase correlation, robust similarity fit to the shifts (0 = off).", in(0, 5));
  k(c.refine_grid, "refine_grid", "Patches per side of the refinement grid.", in(2, 8));
  k(c.min_texture, "min_texture", "Grey-level standard deviation below which a frame is too uniform to register.",
    non_negative());
}

/// Jung et al.'s epipolar background split (seed 003, registration/epipolar.hpp): Harris
/// corners with SIFT (or ORB) descriptors, F from the IMU prior (or RANSAC without one), split
/// by epipolar distance, normalised eight-point refits, RANSAC, then the warp fitted on
/// background points.
struct EpipolarConfig {
  static constexpr std::string_view key_path = "ego.epipolar";
  /// sift or orb descriptors matched; klt: the corners tracked by pyramidal Lucas-Kanade with
  /// a forward-backward check instead (no descriptor; several times faster, small steps only).
  FeatureKind descriptor = FeatureKind::Sift;
  int max_corners = 1000;  ///< Harris corners per frame.
  double harris_quality = 0.001;  ///< Corner response threshold relative to the strongest.
  double harris_k = 0.04;  ///< Harris detector free parameter.
  double min_distance = 6.0;  ///< Minimum corner spacing, pixels.
  double ratio = 0.7;  ///< Lowe ratio test on the two nearest descriptors.
  /// OpenCV's SIFT describes a patch of radius about 5 x size; ORB needs 31.
  double descriptor_size = 0.0;  ///< Pixels; 0 = the descriptor's default.
  double threshold = 1.0;  ///< Epipolar distance above which a feature is foreground, px.
  /// The IMU's error shifts the epipolar lines (more where the flow is large), and a 1 px
  /// first split then refits on a skewed background. Measured on the 3-D scenes with IMU
  /// noise 0.1 deg + 0.02 m per frame: see docs/epipolar.md.
  double prior_threshold = 3.0;  ///< First split with the IMU prior, pixels.
  int iterations = 3;  ///< Split / eight-point refit rounds (seed 003: three suffice).
  /// The plain eight-point fit on the whole background followed movers near their epipolar
  /// lines when objects cover half the image (docs/epipolar.md).
  bool robust_refit = true;
  /// The outlier share the robust refit's least median of squares is sized for when the split
  /// came from a fit to the matches (RANSAC F, or E with intrinsics): the movers within
  /// `threshold` of their epipolar lines. After a split by the IMU's F at prior_threshold it
  /// is sized for 45% (OpenCV's own choice). 0.3: 81 samples per refit instead of 450.
  double refit_outlier_share = 0.3;
  /// After a split by a fit to the matches: the robust refit by RANSAC at `threshold` with its
  /// adaptive stop instead of least median of squares (the split's LMedS takes ~8% of the
  /// epipolar path's instructions; RANSAC ~1%, held-out turning F1 0.013 lower,
  /// docs/parallax.md "Speed", session 9). After an IMU split LMedS stays.
  bool refit_ransac = false;
  double ransac_confidence = 0.999;  ///< RANSAC F (no IMU, and the final outlier removal).
  /// Tighter than `threshold`: at 1 px a wrong F that also explains part of an object often
  /// has more inliers than the true one (measured on the 3-D scenes: 79% split accuracy at
  /// 1 px, 94% at 0.3 px, forward path, 20% coverage).
  double ransac_threshold = 0.3;
  int min_background = 15;  ///< Fewer background features: EgoMotion::ok = false.
  double static_rotation_deg = 0.05;  ///< Static-camera branch below this IMU rotation.
  double static_translation = 0.005;  ///< ... and this translation, metres.
  double static_displacement = 1.5;  ///< Static camera: foreground above this, pixels.
  bool robust_warp = false;  ///< RANSAC warp on the background features.
  /// Not in Jung et al.: independently detected corners are often a different nearby corner,
  /// 1-5 px off, which the 1 px split then calls moving (docs/epipolar.md has the effect).
  int refine_window = 11;
  double refine_max_shift = 6.0;  ///< Drop a match that refinement moves farther than this, px.
};

template <class Keys>
void describe(Keys& k, EpipolarConfig& c) {
  k(c.descriptor, "descriptor",
    "How Harris corners are matched: sift or orb descriptors, or klt (tracked by pyramidal Lucas-Kanade, "
    "forward-backward checked; faster, for small steps).");
  k(c.max_corners, "max_corners", "Harris corners per frame.", in(8, 100000));
  k(c.harris_quality, "harris_quality", "Corner response threshold relative to the strongest.", in_open(0, 1));
  k(c.harris_k, "harris_k", "Harris detector free parameter.", in_open(0, 0.25));
  k(c.min_distance, "min_distance", "Minimum corner spacing, pixels.", in(0, 10000));
  k(c.ratio, "ratio", "Lowe ratio test on the two nearest descriptors.", in_open_closed(0, 1));
  k(c.descriptor_size, "descriptor_size",
    "Keypoint size given to the descriptor, pixels; 0 = the descriptor's default (SIFT 4, ORB 31).", in(1, 128).or_zero());
  k(c.threshold, "threshold", "Epipolar distance above which a feature is foreground, pixels.", positive());
  k(c.prior_threshold, "prior_threshold",
    "Threshold of the first split when F comes from the IMU, pixels; steps down to threshold over the iterations.");
  k.rule(c.prior_threshold >= c.threshold, "prior_threshold", "not be below {threshold}");
  k(c.iterations, "iterations", "Split / eight-point refit rounds (Jung et al.: three suffice).", in(1, 20));
  k(c.robust_refit, "robust_refit",
    "Each refit drops the background's outliers by least median of squares before the eight-point fit (false = Jung "
    "et al.'s plain fit).");
  k(c.refit_outlier_share, "refit_outlier_share",
    "Outlier share the robust refit is sized for after a split by a fit to the matches (no IMU): it draws the standard "
    "number of 7-point samples for ransac_confidence at this share (after an IMU split: 0.45).",
    in(0.05, 0.5));
  k(c.refit_ransac, "refit_ransac",
    "After a split by a fit to the matches (no IMU): the robust refit by RANSAC at threshold (adaptive stop) instead "
    "of least median of squares; cheaper.");
  k(c.ransac_confidence, "ransac_confidence", "RANSAC confidence for F (without IMU, and the final outlier removal).",
    in_open(0, 1));
  k(c.ransac_threshold, "ransac_threshold",
    "Inlier threshold of RANSAC F without IMU and of the final outlier removal, pixels.", positive());
  k(c.min_background, "min_background", "Fewer background features: the ego-motion is not ok.", at_least(8));
  k(c.static_rotation_deg, "static_rotation_deg",
    "Static-camera branch when the IMU rotation is below this, degrees (and the translation below static_translation).",
    non_negative());
  k(c.static_translation, "static_translation", "Static-camera branch: IMU translation below this, metres.",
    non_negative());
  k(c.static_displacement, "static_displacement",
    "Static camera: features that moved more than this are foreground, pixels.", positive());
  k(c.robust_warp, "robust_warp",
    "Fit the warp on the background features with RANSAC (ransac.threshold) instead of least squares.");
  k(c.refine_window, "refine_window", "Sub-pixel Lucas-Kanade refinement of each match: window side, pixels (0 = off).",
    in(5, 101).odd().or_zero());
  k(c.refine_max_shift, "refine_max_shift", "Drop a match that refinement moves farther than this, pixels.",
    positive());
}

/// The checks a registration passes before it is believed (registration/verification.hpp);
/// the hybrid estimator tries its next candidate when one fails.
struct VerifyConfig {
  static constexpr std::string_view key_path = "ego.verify";
  /// KLT: share of the corners that survive the forward-backward check. On a step beyond
  /// LK's reach most tracks fail it (docs/registration.md, "Big steps").
  double min_tracked_share = 0.3;  ///< Correspondences / features, KLT only.
  double min_inlier_share = 0.4;  ///< Inliers / correspondences of the fit.
  int min_inliers = 12;  ///< Inliers of the fit at least.
  double max_disagreement = 3.0;  ///< Mean grid distance between the coarse and the fine warp, px.
  /// The photometric check: a warp that moves the view must explain the pair better than no
  /// motion does, median |cur(W x) - prev(x)| over the shared view at most this share of the
  /// median |cur(x) - prev(x)| there. A warp fitted on a mover (or on chance matches) leaves the
  /// background's whole difference: ratio 1.0-1.6 on the DAVIS pairs written wrong at a stride,
  /// 0.14-0.67 on the right ones (docs/registration.md, "Big steps", session 7). 0 = off.
  double max_residual_ratio = 0.9;
  /// Below this mean grid motion (px) the photometric check is not made: there no motion
  /// leaves about the same difference as the right warp, and the ratio is noise.
  double residual_min_motion = 2.0;
  /// The estimators on KLT correspondences (two-pass, ransac): when their fit is
  /// refused (ok = false) or fails the photometric check, try ORB matching + RANSAC
  /// (ego.hybrid.descriptor_features keypoints), checked by min_inliers and the photometric
  /// check, before writing ok = false. Descriptor matches do not depend on LK's reach, which
  /// a step of a third of the frame exceeds.
  bool fallback = true;
  /// Descriptor matches: the convex hull of the inliers covers at least this share of the
  /// frame. Inliers from one small patch fix a homography only there (measured: a wrong warp,
  /// 603 px off, on 13 inliers within 0.7 % of the frame; right ones 4-21 %).
  double min_inlier_spread = 0.02;
};

template <class Keys>
void describe(Keys& k, VerifyConfig& c) {
  k(c.min_tracked_share, "min_tracked_share",
    "KLT: a registration whose correspondences are a smaller share of the corners (forward-backward survivors) is "
    "not believed.",
    share());
  k(c.min_inlier_share, "min_inlier_share", "A fit with a smaller share of inliers among its correspondences is not believed.",
    share());
  k(c.min_inliers, "min_inliers", "A fit with fewer inliers is not believed.", at_least(3));
  k(c.max_disagreement, "max_disagreement",
    "A fine warp farther than this from the coarse (Fourier-Mellin) one it started from, mean grid distance in pixels, "
    "is not believed.",
    positive());
  k(c.max_residual_ratio, "max_residual_ratio",
    "Photometric check: a warp moving the view by at least residual_min_motion whose median |cur(W x) - prev(x)| "
    "over the shared view exceeds this share of the no-motion difference there is not believed; 0 = off.",
    in(0, 1));
  k(c.residual_min_motion, "residual_min_motion",
    "Mean grid motion of the warp (pixels) from which the photometric check applies.", in(0, 1000));
  k(c.min_inlier_spread, "min_inlier_spread",
    "Descriptor candidates: the convex hull of the fit's inliers must cover at least this share of the frame.",
    share());
  k(c.fallback, "fallback",
    "Two-pass and ransac on KLT: when the fit is refused or fails the photometric check, try ORB "
    "matching + RANSAC (checked) before writing ok = false.");
}

/// The fit of the hybrid estimator's fine warp.
enum class FineFit : std::uint8_t {
  TwoPass,  ///< Two-pass least squares (ego.two_pass).
  Ransac    ///< OpenCV's RANSAC (ego.ransac).
};
template <>
struct EnumNames<FineFit> {
  static constexpr std::string_view what = "fine fit";
  static constexpr std::array<std::pair<FineFit, std::string_view>, 2> names{
      {{FineFit::TwoPass, "two-pass"}, {FineFit::Ransac, "ransac"}}};
};

/// The hybrid coarse-to-fine estimator (registration/hybrid.hpp).
struct HybridConfig {
  static constexpr std::string_view key_path = "ego.hybrid";
  FineFit fine = FineFit::TwoPass;  ///< Fit of the fine warp.
  /// Fourier-Mellin at 160 px wide costs a fraction of 320 and is precise enough to start LK.
  int coarse_width = 160;  ///< Working width of the coarse Fourier-Mellin, pixels.
  bool always_coarse = false;  ///< Run Fourier-Mellin on every pair, not only when KLT alone fails.
  bool descriptor_fallback = true;  ///< Last candidate: ORB matching + RANSAC.
  int descriptor_features = 1000;  ///< ORB keypoints per frame of that candidate.
};

template <class Keys>
void describe(Keys& k, HybridConfig& c) {
  k(c.fine, "fine", "Fit of the fine warp on the KLT correspondences: two-pass or ransac.");
  k(c.coarse_width, "coarse_width",
    "Frames are downscaled to at most this width for the coarse Fourier-Mellin similarity, pixels.", at_least(64));
  k(c.always_coarse, "always_coarse",
    "Start KLT from the Fourier-Mellin prediction on every pair (false: only when KLT from no motion and from the "
    "last pair's motion fails the checks).");
  k(c.descriptor_fallback, "descriptor_fallback",
    "When every KLT candidate fails the checks, try ORB matching with RANSAC before giving up (ok = false).");
  k(c.descriptor_features, "descriptor_features", "ORB keypoints per frame of the descriptor candidate.", at_least(8));
}

/// Ego-motion estimation: which estimator, which warp model, and every estimator's settings.
struct EstimatorConfig {
  static constexpr std::string_view key_path = "ego";
  EstimatorKind kind = EstimatorKind::TwoPass;
  /// The homography: what a rotating camera (any depth) or a plane (any camera motion)
  /// induces exactly; the affine and Jung & Sukhatme's bilinear / pseudo-perspective models
  /// approximate it (docs/registration.md, "The default warp model").
  WarpModelKind model = WarpModelKind::Homography;
  FeatureConfig features;
  TwoPassConfig two_pass;
  ThreeBestConfig three_best;
  RansacConfig ransac;
  FourierMellinConfig fourier_mellin;
  EpipolarConfig epipolar;
  HybridConfig hybrid;
  VerifyConfig verify;
};

template <class Keys>
void describe(Keys& k, EstimatorConfig& c) {
  k(c.kind, "kind",
    "Ego-motion estimator: Jung & Sukhatme's two-pass least squares, the three-best-match affine, OpenCV's RANSAC, "
    "Thoduka et al.'s Fourier-Mellin, Jung et al.'s epipolar split or the hybrid coarse-to-fine (Fourier-Mellin "
    "seeding KLT, checked, with fallbacks; docs/registration.md).");
  k(c.model, "model",
    "Warp model: the homography (exact for a rotating camera or a plane), the affine, Jung & Sukhatme's bilinear and "
    "pseudo-perspective (Eq. 1-3), or the similarity.");
  k.rule(c.kind != EstimatorKind::ThreeBest || c.model == WarpModelKind::Affine || c.three_best.refine, "model",
         "be affine for the three-best estimator without ego.three_best.refine");
  k.section(c.features, "features", "Correspondence extraction (KLT tracking or descriptor matching).");
  k.section(c.two_pass, "two_pass", "Jung & Sukhatme's two-pass (iterated) least squares.");
  k.section(c.three_best, "three_best", "Closed-form affine from the three best matches.");
  k.section(c.ransac, "ransac", "OpenCV's RANSAC fit (estimateAffine2D / findHomography), the baseline.");
  k.section(c.fourier_mellin, "fourier_mellin", "Thoduka et al.'s Fourier-Mellin similarity registration.");
  k.section(c.epipolar, "epipolar",
            "Jung et al.'s epipolar background split: Harris corners + descriptors, F, split by epipolar distance.");
  k.section(c.hybrid, "hybrid", "Coarse-to-fine: Fourier-Mellin predicts where KLT features land, the fine fit follows.");
  k.section(c.verify, "verify", "The checks a registration passes before it is believed (the hybrid estimator).");
}

/// Throw ConfigError naming the first bad key (its full key, e.g. "ego.features.klt_window").
void validate(const FeatureConfig& c);
void validate(const EstimatorConfig& c);

}  // namespace egotrack
