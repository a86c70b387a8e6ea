#pragma once
/// @file render.hpp
/// The particle video renderer: draws one frame's particles, clusters and tracks over the frame,
/// optionally beside the uncompensated and the compensated difference images (the ego-motion
/// report's Figures 2-4 as one video).
///
/// Layout (all deterministic from the input size and the RenderConfig, see output_size()):
///
///     +---------------------------------------------------------------+
///     | header line 1: frame, particles, clusters, tracks, frames/s   |
///     | line 2: each panel's label (and its colour legend)            |
///     +---------------------+---------------------+-------------------+
///     | uncompensated diff  | compensated diff    | particles overlay |   (panels = true)
///     +---------------------+---------------------+-------------------+
///
/// Without panels there is one panel, the overlay; line 2 then holds the ego-motion summary
/// and the weight legend. Small frames are upscaled before drawing (2x below
/// `RenderConfig::upscale_below` pixels of width) rather than drawing tiny text on them, and
/// large ones halved (above `downscale_above`): dots, boxes and labels are drawn at output
/// resolution, so they stay sharp and readable, and text grows with panels wider than 640.
/// Panel sides are rounded up to even numbers because H.264 (yuv420p) needs even sizes; the
/// frame is resized onto that (at most one pixel of stretch).
///
/// Drawing conventions: particles are dots coloured by weight on a log scale (see
/// RenderConfig::weight_decades), heavier dots drawn on top; clusters are 2-sigma covariance
/// ellipses; confirmed tracks are boxes in a stable per-id colour with a filled id label and a
/// trail of recent centres; ended tracks are never drawn, tentative ones only on request.
///
/// Use (one Renderer and one sink per run; both reuse their buffers):
///
///     Renderer renderer(render_config);
///     VideoSink video(out / "overlay.mp4", renderer.output_size(first.size()), fps);  // video_writer.hpp
///     for (each processed frame) {
///       const cv::Mat& image = renderer.render({frame, evidence_or_null, particles, clusters,
///                                               tracks, measured_fps, &ego});
///       video.write(image);
///     }
///     video.close();  // renames overlay.part.mp4 -> overlay.mp4

#include <span>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "egotrack/video/config.hpp"
#include "egotrack/core/types.hpp"

namespace egotrack {

/// What one rendered frame shows. Views only: everything must outlive the render() call.
struct RenderInput {
  const Frame& frame;                          ///< The current frame (color, or gray only).
  const MotionEvidence* evidence = nullptr;    ///< Null on the first frame (panels go black).
  std::span<const Particle> particles = {};    ///< Positions in `frame` pixels.
  std::span<const Cluster> clusters = {};
  std::span<const Track> tracks = {};
  double fps = 0.0;                            ///< Processing rate to print; <= 0: not shown.
  const EgoMotion* ego = nullptr;              ///< Optional: summarised in the header.
};

/// The render geometry for one input size.
struct RenderLayout {
  double scale = 1.0;         ///< Output pixels per frame pixel (before rounding to even).
  cv::Size panel;             ///< One panel, output pixels (even sides).
  int header_height = 0;      ///< Header band above the panels (even).
  int line_height = 0;        ///< One header line.
  int panels = 1;             ///< 1 or 3.
  double font = 0.5;          ///< cv::putText scale.
  int thickness = 1;          ///< Text stroke.
  cv::Size output;            ///< Whole image: panels * panel.width x header + panel.height.
};

/// Colour of a track id: stable across frames and runs, distinct for neighbouring ids (hues
/// stepped by the golden ratio). BGR.
[[nodiscard]] cv::Scalar track_color(int id);

/// Renders frames; owns its output buffer and reuses it (and every scratch buffer) while the
/// input size stays the same.
class Renderer {
 public:
  /// Throws ConfigError (via validate(RenderConfig)) for a bad config.
  explicit Renderer(const RenderConfig& config);

  /// The geometry used for frames of `frame` size. Pure: the same size and config always give
  /// the same layout.
  [[nodiscard]] RenderLayout layout(cv::Size frame) const;
  /// Size of the image render() returns for frames of `frame` size (= layout(frame).output).
  [[nodiscard]] cv::Size output_size(cv::Size frame) const { return layout(frame).output; }

  /// Draws one frame. Precondition: the frame is not empty, and evidence (when given) has the
  /// frame's size. The returned image (CV_8UC3, output_size(frame.size())) is owned by the
  /// renderer and overwritten by the next call.
  const cv::Mat& render(const RenderInput& input);

  /// Maps a point in frame pixels to output pixels inside panel `panel_index` (0-based, left
  /// to right; the overlay is the last panel). Pixel centres map to pixel centres.
  [[nodiscard]] cv::Point2d to_output(cv::Point2d p_frame, cv::Size frame, int panel_index) const;

  /// The colour a particle of relative weight level `level` in [0, 1] gets (0 = lowest).
  [[nodiscard]] cv::Vec3b weight_color(double level) const;

  [[nodiscard]] const RenderConfig& config() const { return config_; }

 private:
  void ensure_layout(cv::Size frame);
  void draw_header(const RenderInput& in);
  void draw_frame_panel(const Frame& frame, cv::Mat& panel);
  void draw_diff_panel(const cv::Mat& diff, const cv::Mat& valid, cv::Mat& panel);
  void draw_particles(std::span<const Particle> particles, cv::Mat& panel);
  void draw_clusters(std::span<const Cluster> clusters, cv::Mat& panel);
  void draw_tracks(std::span<const Track> tracks, cv::Mat& panel);
  // Draws "low [colour bar] high" right-aligned at right_top (a header line), if it fits right
  // of left_limit; returns its left x (right_top.x when it did not fit).
  int draw_legend(cv::Point right_top, int left_limit, const std::vector<cv::Vec3b>& lut, const char* low,
                  const char* high);
  [[nodiscard]] cv::Point2d map(cv::Point2d p) const;

  RenderConfig config_;
  std::vector<cv::Vec3b> particle_lut_;  // 256 colours of the particle colour map
  std::vector<cv::Vec3b> diff_lut_;      // 256 colours of the difference colour map
  std::vector<cv::Point> disc_;          // pixel offsets of one particle dot

  cv::Size frame_size_;                  // size the buffers below were made for
  RenderLayout layout_;
  cv::Mat canvas_;                       // the output
  cv::Mat scratch_;                      // frame-resolution BGR: mapped difference, grey-to-BGR
  std::vector<int> counts_;              // counting sort of particles by colour level
  std::vector<int> order_;
  std::vector<std::uint8_t> levels_;
  std::vector<cv::Point> trail_;
  std::vector<cv::Rect> placed_;         // id labels placed this frame
  std::string text_;
};

}  // namespace egotrack
