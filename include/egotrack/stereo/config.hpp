#pragma once
/// @file stereo/config.hpp
/// Settings of Min & Huang's stereo-motion fusion (seed 002): SGBM disparity, mixed flow
/// between consecutive left frames, visual odometry (V, W) from Eq. 7 over Harris corners,
/// the residual flow as motion evidence, and their segmentation into boxes; with the
/// description of the keys (core/config_keys.hpp).

#include <array>
#include <cstdint>
#include <string_view>
#include <utility>

#include "egotrack/core/config_keys.hpp"
#include "egotrack/core/enum_names.hpp"

namespace egotrack {

/// How the dense flow is measured.
enum class FlowMethod : std::uint8_t {
  DisUltrafast,  ///< cv::DISOpticalFlow, PRESET_ULTRAFAST.
  DisFast,       ///< cv::DISOpticalFlow, PRESET_FAST.
  DisMedium,     ///< cv::DISOpticalFlow, PRESET_MEDIUM (default).
  Farneback,     ///< cv::calcOpticalFlowFarneback (polynomial expansion).
};
template <>
struct EnumNames<FlowMethod> {
  static constexpr std::string_view what = "flow method";
  static constexpr std::array<std::pair<FlowMethod, std::string_view>, 4> names{
      {{FlowMethod::DisUltrafast, "dis-ultrafast"},
       {FlowMethod::DisFast, "dis-fast"},
       {FlowMethod::DisMedium, "dis-medium"},
       {FlowMethod::Farneback, "farneback"}}};
};

/// Min & Huang's stereo path (stereo/disparity.hpp, stereo/odometry.hpp,
/// stereo/residual_flow.hpp).
struct StereoConfig {
  static constexpr std::string_view key_path = "stereo";
  // -- Disparity: cv::StereoSGBM on the rectified pair (minDisparity 0).
  int num_disparities = 64;  ///< Rounded up to a multiple of 16 (SGBM's requirement).
  int block_size = 5;  ///< SGBM matching block side, pixels (odd).
  int uniqueness = 10;  ///< SGBM uniqueness ratio, percent.
  int speckle_window = 100;  ///< SGBM speckle filter region size (0 = off).
  int speckle_range = 2;  ///< SGBM speckle filter disparity range (x16 internally).
  int disp12_max_diff = 1;  ///< SGBM left-right check tolerance, pixels (-1 = off).
  bool three_way = true;  ///< cv::StereoSGBM::MODE_SGBM_3WAY (else MODE_SGBM).
  double min_disparity = 0.5;  ///< (Also marks no-match.)
  // -- Mixed flow between consecutive left frames (current -> previous).
  FlowMethod flow = FlowMethod::DisMedium;  ///< Dense flow method.
  /// The flow against the previous frame warped by the predicted ego flow is the residual
  /// itself (the background barely moves), with the odometry on Lucas-Kanade tracks of its
  /// corners; false: Min & Huang's order, the dense mixed flow first, the odometry sampling it.
  bool compensated_flow = true;
  // -- Visual odometry (Min & Huang 2.4): Harris corners with valid depth.
  int vo_corners = 400;  ///< Harris corners detected in the current left frame.
  double vo_quality = 0.005;  ///< goodFeaturesToTrack quality level (Harris, k = 0.04).
  double vo_min_distance = 8.0;  ///< Minimum corner spacing, pixels.
  int vo_klt_window = 21;  ///< compensated_flow: Lucas-Kanade window side, pixels.
  int vo_klt_levels = 3;  ///< compensated_flow: pyramid levels above the base.
  double vo_max_fb_error = 1.0;  ///< compensated_flow: forward-backward LK check, pixels.
  /// Camera coordinate Y within ground_tolerance of the ground height at that depth.
  bool vo_ground_only = false;
  /// Min & Huang's static-point choice for the hypothesis, every static corner for the fit.
  bool vo_ground_seed = true;
  double camera_height = 1.5;  ///< Camera height above the ground, metres (ground points).
  double camera_tilt_deg = 0.0;  ///< Downward tilt of the optical axis, degrees (ground points).
  double ground_tolerance = 0.25;  ///< Height band of ground points, metres (ground points).
  bool vo_discrete = true;  ///< First-order in rotation, exact in translation.
  double vo_threshold = 1.5;  ///< RANSAC inlier threshold on the flow residual, pixels.
  int vo_iterations = 300;  ///< RANSAC iterations over 3-point (6-equation) samples.
  bool vo_refine = true;  ///< cv::solvePnPRefineLM on the inliers.
  int vo_min_points = 12;  ///< Fewer inlier corners: the motion is not ok.
  /// Measured on the 3-D scenes, frames where a large moving object won the vote had 13-19 %
  /// inliers.
  double vo_min_inlier_share = 0.25;
  unsigned vo_seed = 1;  ///< RANSAC random seed.
  // -- Residual flow -> MotionEvidence.
  bool residual_normalize = true;  ///< Residuals in sigmas (else pixels).
  double flow_sigma = 0.5;  ///< Assumed std of the mixed flow, pixels (normalize).
  double disparity_sigma = 0.25;  ///< Assumed std of the disparity, pixels (normalize).
  double residual_floor = 2.0;  ///< Evidence = clamp((r - floor) / scale, 0, 1).
  double residual_scale = 6.0;  ///< See residual_floor.
  int margin = 4;  ///< Pixels this close to the border are invalid.
  /// Min & Huang compute on edges only: the disparity (found along rows) is not determined
  /// on surfaces without texture along x.
  double min_texture = 4.0;
  /// compensated_flow: a residual where the ego-warped previous frame already matches the
  /// current one is dense flow's halo (DIS spreads an object's flow over its patches), not motion.
  double photometric_gate = 12.0;
  // -- Min & Huang's own segmentation of the residual flow into boxes (2.5).
  double seg_min_threshold = 3.0;  ///< Lower bound of the Otsu threshold (the residual's units).
  int seg_close = 5;  ///< Side of the closing before connected components (0 = off).
  int seg_min_area = 80;  ///< Components with fewer pixels are dropped.
  int seg_min_side = 8;  ///< Boxes narrower or lower than this are dropped, pixels.
  double seg_max_box_area = 0.5;  ///< Boxes larger than this share of the frame are dropped.
};

template <class Keys>
void describe(Keys& k, StereoConfig& c) {
  k(c.num_disparities, "num_disparities", "SGBM disparity search range, pixels (rounded up to a multiple of 16).",
    in(1, 512));
  k(c.block_size, "block_size", "SGBM matching block side, pixels (odd).", in(1, 31).odd());
  k(c.uniqueness, "uniqueness", "SGBM uniqueness ratio, percent.", in(0, 100));
  k(c.speckle_window, "speckle_window", "SGBM speckle filter region size (0 = off).", non_negative());
  k(c.speckle_range, "speckle_range", "SGBM speckle filter disparity range.", non_negative());
  k(c.disp12_max_diff, "disp12_max_diff", "SGBM left-right check tolerance, pixels (-1 = off).", at_least(-1));
  k(c.three_way, "three_way", "SGBM MODE_SGBM_3WAY (else MODE_SGBM).");
  k(c.min_disparity, "min_disparity", "Disparities below this are invalid, pixels.", non_negative());
  k.rule(c.min_disparity < c.num_disparities, "min_disparity", "be below {num_disparities}");
  k(c.flow, "flow", "Mixed flow between consecutive left frames: DIS (preset) or Farneback.");
  k(c.compensated_flow, "compensated_flow",
    "Dense flow against the previous frame warped by the ego flow (the residual directly), odometry on LK tracks; "
    "false: Min & Huang's mixed flow first.");
  k(c.vo_corners, "vo_corners", "Harris corners detected for the visual odometry.", in(6, 100000));
  k(c.vo_quality, "vo_quality", "goodFeaturesToTrack quality level of those corners.", in_open(0, 1));
  k(c.vo_min_distance, "vo_min_distance", "Minimum corner spacing, pixels.", in(0, 10000));
  k(c.vo_klt_window, "vo_klt_window", "compensated_flow: Lucas-Kanade window side, pixels.", in(3, 101));
  k(c.vo_klt_levels, "vo_klt_levels", "compensated_flow: Lucas-Kanade pyramid levels above the base.", in(0, 8));
  k(c.vo_max_fb_error, "vo_max_fb_error", "compensated_flow: forward-backward Lucas-Kanade check, pixels.", positive());
  k(c.vo_ground_only, "vo_ground_only", "Use only corners on the ground plane (Min & Huang's height constraint, Eq. 8).");
  k(c.vo_ground_seed, "vo_ground_seed",
    "Draw the RANSAC samples from ground points only (when at least 6), inliers counted over all corners.");
  k(c.camera_height, "camera_height", "Camera height above the ground, metres (ground points).", positive());
  k(c.camera_tilt_deg, "camera_tilt_deg", "Downward tilt of the optical axis, degrees (ground points).",
    in_open(-80, 80));
  k(c.ground_tolerance, "ground_tolerance", "Height band of ground points, metres (ground points).", positive());
  k(c.vo_discrete, "vo_discrete",
    "Eq. 7 with the matched position in the depth-change terms (exact in translation); false: the literal "
    "instantaneous model.");
  k(c.vo_threshold, "vo_threshold", "RANSAC inlier threshold on the flow residual, pixels.", positive());
  k(c.vo_iterations, "vo_iterations", "RANSAC iterations over 3-point samples.", in(1, 100000));
  k(c.vo_refine, "vo_refine", "Refine the rigid motion on the inliers with cv::solvePnPRefineLM.");
  k(c.vo_min_points, "vo_min_points", "Fewer inlier corners: the motion is not ok.", at_least(3));
  k(c.vo_min_inlier_share, "vo_min_inlier_share", "A smaller share of the points as inliers: the motion is not ok.",
    share());
  k(c.vo_seed, "vo_seed", "RANSAC random seed.");
  k(c.residual_normalize, "residual_normalize",
    "Divide the residual flow by its predicted std (flow and disparity noise); false: pixels.");
  k(c.flow_sigma, "flow_sigma", "Assumed std of the mixed flow, pixels (residual_normalize).", positive());
  k(c.disparity_sigma, "disparity_sigma", "Assumed std of the disparity, pixels (residual_normalize).", non_negative());
  k(c.residual_floor, "residual_floor", "Evidence = clamp((r - residual_floor) / residual_scale, 0, 1).",
    non_negative());
  k(c.residual_scale, "residual_scale", "See residual_floor (sigmas, or pixels without residual_normalize).",
    positive());
  k(c.margin, "margin", "Pixels this close to the border are invalid.", non_negative());
  k(c.min_texture, "min_texture",
    "Pixels whose 5x5 mean horizontal gradient (|Sobel x|, grey levels) is below this are invalid (Min & Huang compute "
    "on edges only); 0 = off.",
    non_negative());
  k(c.photometric_gate, "photometric_gate",
    "compensated_flow: no evidence where |current - ego-warped previous| (3x3 max, grey levels) is below this, i.e. "
    "where the depth already explains the pixel; 0 = off.",
    in(0, 255));
  k(c.seg_min_threshold, "seg_min_threshold", "Min & Huang's boxes: lower bound of the Otsu threshold on the residual.",
    non_negative());
  k(c.seg_close, "seg_close", "Min & Huang's boxes: closing before connected components (0 = off).",
    in(2, 51).or_zero());
  k(c.seg_min_area, "seg_min_area", "Min & Huang's boxes: components with fewer pixels are dropped.", at_least(1));
  k(c.seg_min_side, "seg_min_side", "Min & Huang's boxes: boxes narrower or lower than this are dropped, pixels.",
    at_least(1));
  k(c.seg_max_box_area, "seg_max_box_area",
    "Min & Huang's boxes: larger boxes than this share of the frame are dropped.", in_open_closed(0, 1));
}

/// Throws ConfigError naming the first bad key.
void validate(const StereoConfig& c);

}  // namespace egotrack
