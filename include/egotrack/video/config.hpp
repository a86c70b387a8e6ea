#pragma once
/// @file video/config.hpp
/// Settings of the overlay renderer (video/render.hpp), with the description of their keys
/// (core/config_keys.hpp).

#include <array>
#include <cstdint>
#include <string_view>
#include <utility>

#include "egotrack/core/config_keys.hpp"
#include "egotrack/core/enum_names.hpp"

namespace egotrack {

/// Colour maps the renderer can use (OpenCV's cv::COLORMAP_* of the same name).
enum class ColorMapKind : std::uint8_t { Turbo, Inferno, Viridis, Magma, Plasma, Jet, Hot, Bone };
template <>
struct EnumNames<ColorMapKind> {
  static constexpr std::string_view what = "colour map";
  static constexpr std::array<std::pair<ColorMapKind, std::string_view>, 8> names{
      {{ColorMapKind::Turbo, "turbo"},
       {ColorMapKind::Inferno, "inferno"},
       {ColorMapKind::Viridis, "viridis"},
       {ColorMapKind::Magma, "magma"},
       {ColorMapKind::Plasma, "plasma"},
       {ColorMapKind::Jet, "jet"},
       {ColorMapKind::Hot, "hot"},
       {ColorMapKind::Bone, "bone"}}};
};

/// The overlay video / PNG renderer. Sizes are in output (render) pixels.
struct RenderConfig {
  static constexpr std::string_view key_path = "render";
  bool panels = false;
  /// Text and dots are drawn at output resolution, so a 320x240 input still gets readable
  /// labels and a 1920x1080 one does not make a 5760-pixel-wide panel video.
  double scale = 0.0;
  int upscale_below = 480;  ///< Automatic scale: frames narrower than this are doubled.
  int downscale_above = 1280;  ///< Automatic scale: frames wider are halved (0 = never).
  int particle_radius = 2;  ///< Dot radius in output pixels (0 = one pixel).
  int max_particles = 5000;  ///< Draw at most this many (an even subsample beyond).
  ColorMapKind particle_colormap = ColorMapKind::Turbo;  ///< Weight colours, low -> high.
  ColorMapKind diff_colormap = ColorMapKind::Inferno;  ///< Difference panels (0 = black).
  /// The compensated difference is mostly small, so a full [0, 1] scale would look black.
  double diff_display_max = 0.25;
  double weight_decades = 2.0;  ///< Log-scale span of the weight colours.
  double frame_brightness = 0.65;  ///< Multiplier on the frame under the overlay, so dots stand out.
  int trail_length = 20;  ///< Recent track centres drawn as a trail (0 = none).
  double font_scale = 0.5;  ///< cv::putText scale for a 640-pixel-wide panel; grows with width.
  bool draw_tentative = false;  ///< Also draw tentative tracks (thin, grey, no id label).
  bool draw_clusters = true;  ///< Draw each cluster's 2-sigma covariance ellipse.
};

template <class Keys>
void describe(Keys& k, RenderConfig& c) {
  k(c.panels, "panels",
    "Three labelled panels side by side (raw difference, compensated difference, particles); false: the overlay alone.");
  k(c.scale, "scale", "Scale of the frame before drawing; 0 = automatic (see upscale_below, downscale_above).",
    in(0, 8));
  k(c.upscale_below, "upscale_below", "Automatic scale: frames narrower than this are doubled.", non_negative());
  k(c.downscale_above, "downscale_above", "Automatic scale: wider frames are halved until they fit (0 = never).",
    non_negative());
  k.rule(c.downscale_above == 0 || c.downscale_above >= 2LL * c.upscale_below, "downscale_above",
         "be 0 or at least twice {upscale_below}");
  k(c.particle_radius, "particle_radius", "Particle dot radius, output pixels (0 = one pixel).", in(0, 16));
  k(c.max_particles, "max_particles", "Draw at most this many particles (an even subsample beyond).", non_negative());
  k(c.particle_colormap, "particle_colormap", "Colour map of particle weights, low to high.");
  k(c.diff_colormap, "diff_colormap", "Colour map of the difference panels.");
  k(c.diff_display_max, "diff_display_max", "Differences at or above this get the top colour.", in(1e-6, 1));
  k(c.weight_decades, "weight_decades",
    "Weights are coloured on a log scale spanning this many decades below the largest.", in_open_closed(0, 12));
  k(c.frame_brightness, "frame_brightness", "Multiplier on the frame under the overlay, so dots stand out.", share());
  k(c.trail_length, "trail_length", "Recent track centres drawn as a trail (0 = none).", non_negative());
  k(c.font_scale, "font_scale", "cv::putText scale for a 640-pixel-wide panel; grows with width.", in(0.2, 4));
  k(c.draw_tentative, "draw_tentative", "Also draw tentative tracks (thin, grey, no id label).");
  k(c.draw_clusters, "draw_clusters", "Draw each cluster's 2-sigma covariance ellipse.");
}

/// Throws ConfigError naming the first bad key.
void validate(const RenderConfig& c);

}  // namespace egotrack
