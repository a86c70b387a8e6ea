#include "egotrack/config.hpp"

#include <fmt/format.h>

#include "egotrack/core/error.hpp"

namespace egotrack {
namespace {

// One message shape for every bad value: "<key> (<value>) must <rule>".
template <class T>
void require(bool ok, std::string_view key, const T& value, std::string_view rule) {
  if (!ok) throw ConfigError(fmt::format("{} ({}) must {}", key, value, rule));
}

void require_share(std::string_view key, double v) { require(v >= 0.0 && v <= 1.0, key, v, "lie in [0, 1]"); }
void require_positive(std::string_view key, double v) { require(v > 0.0, key, v, "be positive"); }
void require_non_negative(std::string_view key, double v) { require(v >= 0.0, key, v, "not be negative"); }

}  // namespace

std::string_view to_string(FeatureKind kind) {
  switch (kind) {
    case FeatureKind::Klt: return "klt";
    case FeatureKind::Orb: return "orb";
    case FeatureKind::Sift: return "sift";
  }
  return "unknown";
}

FeatureKind parse_feature_kind(std::string_view name) {
  for (auto k : {FeatureKind::Klt, FeatureKind::Orb, FeatureKind::Sift}) {
    if (name == to_string(k)) return k;
  }
  throw ConfigError(fmt::format("unknown features '{}' (expected klt, orb or sift)", name));
}

std::string_view to_string(EstimatorKind kind) {
  switch (kind) {
    case EstimatorKind::TwoPass: return "two-pass";
    case EstimatorKind::ThreeBest: return "three-best";
    case EstimatorKind::Ransac: return "ransac";
    case EstimatorKind::FourierMellin: return "fourier-mellin";
    case EstimatorKind::Epipolar: return "epipolar";
  }
  return "unknown";
}

EstimatorKind parse_estimator_kind(std::string_view name) {
  for (auto k : {EstimatorKind::TwoPass, EstimatorKind::ThreeBest, EstimatorKind::Ransac,
                 EstimatorKind::FourierMellin, EstimatorKind::Epipolar}) {
    if (name == to_string(k)) return k;
  }
  throw ConfigError(fmt::format(
      "unknown estimator '{}' (expected two-pass, three-best, ransac, fourier-mellin or epipolar)", name));
}

std::string_view to_string(FlowMethod method) {
  switch (method) {
    case FlowMethod::DisUltrafast: return "dis-ultrafast";
    case FlowMethod::DisFast: return "dis-fast";
    case FlowMethod::DisMedium: return "dis-medium";
    case FlowMethod::Farneback: return "farneback";
  }
  return "unknown";
}

FlowMethod parse_flow_method(std::string_view name) {
  for (auto m : {FlowMethod::DisUltrafast, FlowMethod::DisFast, FlowMethod::DisMedium, FlowMethod::Farneback}) {
    if (name == to_string(m)) return m;
  }
  throw ConfigError(fmt::format("unknown flow method '{}' (expected dis-ultrafast, dis-fast, dis-medium or farneback)", name));
}

std::string_view to_string(ColorMapKind kind) {
  switch (kind) {
    case ColorMapKind::Turbo: return "turbo";
    case ColorMapKind::Inferno: return "inferno";
    case ColorMapKind::Viridis: return "viridis";
    case ColorMapKind::Magma: return "magma";
    case ColorMapKind::Plasma: return "plasma";
    case ColorMapKind::Jet: return "jet";
    case ColorMapKind::Hot: return "hot";
    case ColorMapKind::Bone: return "bone";
  }
  return "unknown";
}

ColorMapKind parse_color_map(std::string_view name) {
  for (auto k : {ColorMapKind::Turbo, ColorMapKind::Inferno, ColorMapKind::Viridis, ColorMapKind::Magma,
                 ColorMapKind::Plasma, ColorMapKind::Jet, ColorMapKind::Hot, ColorMapKind::Bone}) {
    if (name == to_string(k)) return k;
  }
  throw ConfigError(fmt::format(
      "unknown colour map '{}' (expected turbo, inferno, viridis, magma, plasma, jet, hot or bone)", name));
}

void validate(const FeatureConfig& c) {
  require(c.max_features >= 8, "features.max_features", c.max_features, "be at least 8");
  require(c.quality_level > 0.0 && c.quality_level < 1.0, "features.quality_level", c.quality_level, "lie in (0, 1)");
  require_non_negative("features.min_distance", c.min_distance);
  require(c.klt_window >= 3 && c.klt_window % 2 == 1, "features.klt_window", c.klt_window, "be odd and at least 3");
  require(c.klt_levels >= 0 && c.klt_levels <= 8, "features.klt_levels", c.klt_levels, "lie in [0, 8]");
  require_positive("features.max_fb_error", c.max_fb_error);
  require(c.detect_level >= 0 && c.detect_level <= c.klt_levels, "features.detect_level", c.detect_level,
          fmt::format("lie in [0, features.klt_levels ({})]", c.klt_levels));
  require(c.klt_iterations >= 1, "features.klt_iterations", c.klt_iterations, "be at least 1");
  require(c.grid >= 0 && c.grid <= 32, "features.grid", c.grid, "lie in [0, 32]");
  require(c.ratio > 0.0 && c.ratio <= 1.0, "features.ratio", c.ratio, "lie in (0, 1]");
  require(c.min_correspondences >= 3, "features.min_correspondences", c.min_correspondences, "be at least 3");
}

void validate(const EstimatorConfig& c) {
  validate(c.features);
  require_positive("two_pass.epsilon", c.two_pass.epsilon);
  require_positive("two_pass.mad_factor", c.two_pass.mad_factor);
  require_positive("two_pass.epsilon_min", c.two_pass.epsilon_min);
  require(c.two_pass.epsilon_min <= c.two_pass.epsilon, "two_pass.epsilon_min", c.two_pass.epsilon_min,
          fmt::format("not exceed two_pass.epsilon ({})", c.two_pass.epsilon));
  require(c.two_pass.max_passes >= 2, "two_pass.max_passes", c.two_pass.max_passes, "be at least 2");
  require(c.two_pass.trim > 0.0 && c.two_pass.trim <= 1.0, "two_pass.trim", c.two_pass.trim, "lie in (0, 1]");
  require(c.two_pass.trim_passes >= 0, "two_pass.trim_passes", c.two_pass.trim_passes, "not be negative");
  require(c.three_best.min_triangle_area > 0.0 && c.three_best.min_triangle_area < 0.5,
          "three_best.min_triangle_area", c.three_best.min_triangle_area, "lie in (0, 0.5)");
  require(c.three_best.candidates >= 3, "three_best.candidates", c.three_best.candidates, "be at least 3");
  require_positive("ransac.threshold", c.ransac.threshold);
  require(c.ransac.max_iters >= 1, "ransac.max_iters", c.ransac.max_iters, "be at least 1");
  require(c.ransac.confidence > 0.0 && c.ransac.confidence < 1.0, "ransac.confidence", c.ransac.confidence, "lie in (0, 1)");
  require_share("fourier_mellin.min_peak", c.fourier_mellin.min_peak);
  require(c.fourier_mellin.log_polar_size >= 32, "fourier_mellin.log_polar_size", c.fourier_mellin.log_polar_size,
          "be at least 32");
  require_non_negative("fourier_mellin.high_pass", c.fourier_mellin.high_pass);
  require_share("fourier_mellin.polar_whitening", c.fourier_mellin.polar_whitening);
  require(c.fourier_mellin.max_work_width == 0 || c.fourier_mellin.max_work_width >= 64,
          "fourier_mellin.max_work_width", c.fourier_mellin.max_work_width, "be 0 or at least 64");
  require(c.fourier_mellin.candidates >= 1 && c.fourier_mellin.candidates <= 8, "fourier_mellin.candidates",
          c.fourier_mellin.candidates, "lie in [1, 8]");
  require(c.fourier_mellin.refine_passes >= 0 && c.fourier_mellin.refine_passes <= 5,
          "fourier_mellin.refine_passes", c.fourier_mellin.refine_passes, "lie in [0, 5]");
  require(c.fourier_mellin.refine_grid >= 2 && c.fourier_mellin.refine_grid <= 8,
          "fourier_mellin.refine_grid", c.fourier_mellin.refine_grid, "lie in [2, 8]");
  require_non_negative("fourier_mellin.min_texture", c.fourier_mellin.min_texture);
  const auto& e = c.epipolar;
  require(e.descriptor != FeatureKind::Klt, "epipolar.descriptor", to_string(e.descriptor), "be sift or orb");
  require(e.max_corners >= 8, "epipolar.max_corners", e.max_corners, "be at least 8");
  require(e.harris_quality > 0.0 && e.harris_quality < 1.0, "epipolar.harris_quality", e.harris_quality,
          "lie in (0, 1)");
  require(e.harris_k > 0.0 && e.harris_k < 0.25, "epipolar.harris_k", e.harris_k, "lie in (0, 0.25)");
  require_non_negative("epipolar.min_distance", e.min_distance);
  require(e.ratio > 0.0 && e.ratio <= 1.0, "epipolar.ratio", e.ratio, "lie in (0, 1]");
  require_non_negative("epipolar.descriptor_size", e.descriptor_size);
  require_positive("epipolar.threshold", e.threshold);
  require(e.prior_threshold >= e.threshold, "epipolar.prior_threshold", e.prior_threshold,
          fmt::format("not be below epipolar.threshold ({})", e.threshold));
  require(e.iterations >= 1 && e.iterations <= 20, "epipolar.iterations", e.iterations, "lie in [1, 20]");
  require(e.ransac_confidence > 0.0 && e.ransac_confidence < 1.0, "epipolar.ransac_confidence",
          e.ransac_confidence, "lie in (0, 1)");
  require_positive("epipolar.ransac_threshold", e.ransac_threshold);
  require(e.min_background >= 8, "epipolar.min_background", e.min_background, "be at least 8 (eight-point)");
  require_non_negative("epipolar.static_rotation_deg", e.static_rotation_deg);
  require_non_negative("epipolar.static_translation", e.static_translation);
  require_positive("epipolar.static_displacement", e.static_displacement);
  require(e.refine_window == 0 || (e.refine_window >= 5 && e.refine_window % 2 == 1), "epipolar.refine_window",
          e.refine_window, "be 0 (off) or odd and at least 5");
  require_positive("epipolar.refine_max_shift", e.refine_max_shift);
  if (c.kind == EstimatorKind::ThreeBest && c.model != WarpModelKind::Affine) {
    throw ConfigError(fmt::format("ego.model ({}) must be affine for the three-best estimator", to_string(c.model)));
  }
}

void validate(const CompensationConfig& c) {
  require(c.margin >= 0, "compensation.margin", c.margin, "not be negative");
  require(c.blur == 0 || (c.blur >= 3 && c.blur % 2 == 1), "compensation.blur", c.blur, "be 0 or odd and at least 3");
  require(c.noise_floor >= 0.0 && c.noise_floor < 1.0, "compensation.noise_floor", c.noise_floor, "lie in [0, 1)");
  require_non_negative("compensation.gradient_suppression", c.gradient_suppression);
}

void validate(const ParticleFilterConfig& c) {
  require(c.n_min >= 1, "filter.n_min", c.n_min, "be at least 1");
  require(c.n_min <= c.n_max, "filter.n_min", c.n_min, fmt::format("not exceed filter.n_max ({})", c.n_max));
  require(c.n_max <= 10'000'000, "filter.n_max", c.n_max, "not exceed 10000000");
  require(c.kld_epsilon > 0.0 && c.kld_epsilon < 1.0, "filter.kld_epsilon", c.kld_epsilon, "lie in (0, 1)");
  require(c.kld_delta > 0.0 && c.kld_delta < 1.0, "filter.kld_delta", c.kld_delta, "lie in (0, 1)");
  require_positive("filter.bin_size", c.bin_size);
  require_positive("filter.bin_velocity", c.bin_velocity);
  require(c.window >= 1, "filter.window", c.window, "be at least 1");
  require_positive("filter.likelihood_floor", c.likelihood_floor);
  require_positive("filter.likelihood_power", c.likelihood_power);
  require_non_negative("filter.position_noise", c.position_noise);
  require_non_negative("filter.velocity_noise", c.velocity_noise);
  require_share("filter.velocity_damping", c.velocity_damping);
  require_share("filter.inject_evidence", c.inject_evidence);
  require_share("filter.inject_uniform", c.inject_uniform);
  require_share("filter.mode_balance", c.mode_balance);
  require(c.inject_evidence + c.inject_uniform <= 1.0, "filter.inject_evidence + filter.inject_uniform",
          c.inject_evidence + c.inject_uniform, "not exceed 1");
  require(c.chunk >= 1, "filter.chunk", c.chunk, "be at least 1");
}

void validate(const ClusterConfig& c) {
  require_positive("cluster.cell", c.cell);
  require_share("cluster.min_mass", c.min_mass);
  require(c.min_particles >= 1, "cluster.min_particles", c.min_particles, "be at least 1");
  require_non_negative("cluster.min_cell_weight", c.min_cell_weight);
  require_share("cluster.support_threshold", c.support_threshold);
  require_share("cluster.support_relative", c.support_relative);
  require(c.max_box_area > 0.0 && c.max_box_area <= 1.0, "cluster.max_box_area", c.max_box_area, "lie in (0, 1]");
}

void validate(const TrackManagerConfig& c) {
  require_positive("tracks.gate", c.gate);
  require_share("tracks.min_iou_gate", c.min_iou_gate);
  require(c.confirm_hits >= 1, "tracks.confirm_hits", c.confirm_hits, "be at least 1");
  require(c.max_misses >= 0, "tracks.max_misses", c.max_misses, "not be negative");
  require(c.box_smoothing >= 0.0 && c.box_smoothing < 1.0, "tracks.box_smoothing", c.box_smoothing, "lie in [0, 1)");
  require(c.trail_length >= 0, "tracks.trail_length", c.trail_length, "not be negative");
  require_non_negative("tracks.min_own_speed", c.min_own_speed);
}

std::string_view to_string(EdgeMaskSource source) {
  switch (source) {
    case EdgeMaskSource::Frame: return "frame";
    case EdgeMaskSource::Threshold: return "threshold";
  }
  return "unknown";
}

EdgeMaskSource parse_edge_mask_source(std::string_view name) {
  for (auto s : {EdgeMaskSource::Frame, EdgeMaskSource::Threshold}) {
    if (name == to_string(s)) return s;
  }
  throw ConfigError(fmt::format("unknown detection.edge_source '{}' (expected frame or threshold)", name));
}

void validate(const DetectionConfig& c) {
  require(c.threshold > 0.0 && c.threshold < 1.0, "detection.threshold", c.threshold, "lie in (0, 1)");
  require_share("detection.quantile", c.quantile);
  require_non_negative("detection.noise_factor", c.noise_factor);
  require(c.shift_tolerance >= 0.0 && c.shift_tolerance <= 1.0, "detection.shift_tolerance", c.shift_tolerance,
          "lie in [0, 1]");
  require_share("detection.gate_min_share", c.gate_min_share);
  require(c.gate_blur == 0 || (c.gate_blur >= 3 && c.gate_blur <= 31 && c.gate_blur % 2 == 1), "detection.gate_blur",
          c.gate_blur, "be 0 or odd in [3, 31]");
  require_non_negative("detection.canny_low", c.canny_low);
  require(c.canny_high >= c.canny_low, "detection.canny_high", c.canny_high,
          fmt::format("not be below detection.canny_low ({})", c.canny_low));
  require(c.edge_aspect >= 1.0, "detection.edge_aspect", c.edge_aspect, "be at least 1");
  require(c.edge_min_length >= 2, "detection.edge_min_length", c.edge_min_length, "be at least 2");
  require(c.edge_band >= 0 && c.edge_band <= 50, "detection.edge_band", c.edge_band, "lie in [0, 50]");
  require(c.open_size >= 0 && c.open_size <= 31, "detection.open_size", c.open_size, "lie in [0, 31]");
  require(c.close_size >= 0 && c.close_size <= 31, "detection.close_size", c.close_size, "lie in [0, 31]");
  require(c.cluster_distance >= 1 && c.cluster_distance <= 100, "detection.cluster_distance", c.cluster_distance,
          "lie in [1, 100]");
  require(c.min_pixels >= 1, "detection.min_pixels", c.min_pixels, "be at least 1");
  require(c.min_box_side >= 1, "detection.min_box_side", c.min_box_side, "be at least 1");
  require_share("detection.min_fill", c.min_fill);
  require(c.max_box_area > 0.0 && c.max_box_area <= 1.0, "detection.max_box_area", c.max_box_area, "lie in (0, 1]");
}

void validate(const TrackerConfig& c) {
  validate(c.ego);
  validate(c.compensation);
  validate(c.filter);
  validate(c.cluster);
  validate(c.tracks);
  require(c.exclude_margin >= 0.0 && c.exclude_margin <= 1.0, "exclude_margin", c.exclude_margin, "lie in [0, 1]");
  require(c.threads >= 0, "threads", c.threads, "not be negative (0 = all cores)");
}

void validate(const StereoConfig& c) {
  require(c.num_disparities >= 1 && c.num_disparities <= 512, "stereo.num_disparities", c.num_disparities,
          "lie in [1, 512]");
  require(c.block_size >= 1 && c.block_size <= 31 && c.block_size % 2 == 1, "stereo.block_size", c.block_size,
          "be odd and in [1, 31]");
  require(c.uniqueness >= 0 && c.uniqueness <= 100, "stereo.uniqueness", c.uniqueness, "lie in [0, 100]");
  require(c.speckle_window >= 0, "stereo.speckle_window", c.speckle_window, "not be negative");
  require(c.speckle_range >= 0, "stereo.speckle_range", c.speckle_range, "not be negative");
  require(c.disp12_max_diff >= -1, "stereo.disp12_max_diff", c.disp12_max_diff, "be -1 (off) or more");
  require(c.min_disparity >= 0.0 && c.min_disparity < c.num_disparities, "stereo.min_disparity", c.min_disparity,
          fmt::format("lie in [0, stereo.num_disparities ({}))", c.num_disparities));
  require(c.vo_corners >= 6, "stereo.vo_corners", c.vo_corners, "be at least 6");
  require(c.vo_quality > 0.0 && c.vo_quality < 1.0, "stereo.vo_quality", c.vo_quality, "lie in (0, 1)");
  require_non_negative("stereo.vo_min_distance", c.vo_min_distance);
  require(c.vo_klt_window >= 3, "stereo.vo_klt_window", c.vo_klt_window, "be at least 3");
  require(c.vo_klt_levels >= 0 && c.vo_klt_levels <= 8, "stereo.vo_klt_levels", c.vo_klt_levels, "lie in [0, 8]");
  require_positive("stereo.vo_max_fb_error", c.vo_max_fb_error);
  require_positive("stereo.camera_height", c.camera_height);
  require(c.camera_tilt_deg > -80.0 && c.camera_tilt_deg < 80.0, "stereo.camera_tilt_deg", c.camera_tilt_deg,
          "lie in (-80, 80)");
  require_positive("stereo.ground_tolerance", c.ground_tolerance);
  require_positive("stereo.vo_threshold", c.vo_threshold);
  require(c.vo_iterations >= 1, "stereo.vo_iterations", c.vo_iterations, "be at least 1");
  require(c.vo_min_points >= 3, "stereo.vo_min_points", c.vo_min_points, "be at least 3");
  require_share("stereo.vo_min_inlier_share", c.vo_min_inlier_share);
  require_positive("stereo.flow_sigma", c.flow_sigma);
  require_non_negative("stereo.disparity_sigma", c.disparity_sigma);
  require_non_negative("stereo.residual_floor", c.residual_floor);
  require_positive("stereo.residual_scale", c.residual_scale);
  require(c.margin >= 0, "stereo.margin", c.margin, "not be negative");
  require_non_negative("stereo.min_texture", c.min_texture);
  require_non_negative("stereo.seg_min_threshold", c.seg_min_threshold);
  require(c.seg_close == 0 || (c.seg_close >= 2 && c.seg_close <= 51), "stereo.seg_close", c.seg_close,
          "be 0 (off) or in [2, 51]");
  require(c.seg_min_area >= 1, "stereo.seg_min_area", c.seg_min_area, "be at least 1");
  require(c.seg_min_side >= 1, "stereo.seg_min_side", c.seg_min_side, "be at least 1");
  require(c.seg_max_box_area > 0.0 && c.seg_max_box_area <= 1.0, "stereo.seg_max_box_area", c.seg_max_box_area,
          "lie in (0, 1]");
}

void validate(const EvaluationConfig& c) {
  require(c.iou > 0.0 && c.iou <= 1.0, "eval.iou", c.iou, "lie in (0, 1]");
  require(c.omega_b >= 0.0 && c.omega_b < 1.0, "eval.omega_b", c.omega_b, "lie in [0, 1)");
  require(c.omega_g >= 0.0 && c.omega_g < 1.0, "eval.omega_g", c.omega_g, "lie in [0, 1)");
  require(!c.classes.empty(), "eval.classes", "[]", "name at least one class");
}

void validate(const RenderConfig& c) {
  require(c.scale >= 0.0 && c.scale <= 8.0, "render.scale", c.scale, "lie in [0, 8] (0 = automatic)");
  require(c.upscale_below >= 0, "render.upscale_below", c.upscale_below, "not be negative");
  require(c.downscale_above >= 0, "render.downscale_above", c.downscale_above, "not be negative (0 = never)");
  require(c.downscale_above == 0 || c.downscale_above >= 2 * c.upscale_below, "render.downscale_above",
          c.downscale_above, fmt::format("be 0 or at least twice render.upscale_below ({})", c.upscale_below));
  require(c.particle_radius >= 0 && c.particle_radius <= 16, "render.particle_radius", c.particle_radius,
          "lie in [0, 16]");
  require(c.max_particles >= 0, "render.max_particles", c.max_particles, "not be negative");
  require(c.diff_display_max > 0.0 && c.diff_display_max <= 1.0, "render.diff_display_max", c.diff_display_max,
          "lie in (0, 1]");
  require(c.weight_decades > 0.0 && c.weight_decades <= 12.0, "render.weight_decades", c.weight_decades,
          "lie in (0, 12]");
  require(c.frame_brightness >= 0.0 && c.frame_brightness <= 1.0, "render.frame_brightness", c.frame_brightness,
          "lie in [0, 1]");
  require(c.trail_length >= 0, "render.trail_length", c.trail_length, "not be negative");
  require(c.font_scale >= 0.2 && c.font_scale <= 4.0, "render.font_scale", c.font_scale, "lie in [0.2, 4]");
}

}  // namespace egotrack
