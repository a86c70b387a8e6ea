#pragma once
/// @file threshold_detector.hpp
/// Thoduka et al.'s threshold detector: motion detection by temporal differencing (their 3.II), as
/// a stage on its own: it turns one frame's MotionEvidence into boxes of independently moving
/// things, without the particle filter. Threshold (from a histogram), a shift-tolerant gate
/// (sub-pixel misregistration; not in the paper), edge mask (straight edges are registration
/// errors), morphology, clustering into blobs, boxes filtered by size and fill.

#include <cstdint>
#include <vector>

#include <opencv2/core.hpp>

#include "egotrack/evidence/config.hpp"
#include "egotrack/core/types.hpp"

namespace egotrack {

/// The threshold detector. Buffers are allocated on the first frame (and when the frame
/// size changes) and reused; not thread-safe, one instance per stream.
class ThresholdDetector {
 public:
  /// Throws ConfigError for an invalid configuration (validate(DetectionConfig)).
  explicit ThresholdDetector(const DetectionConfig& config);

  /// Boxes (left, top, width, height in pixels of `cur`) of the moving blobs, largest
  /// first. Preconditions: `evidence` satisfies the MotionEvidence invariants and has the
  /// size of `cur.gray` (else InputError). Returns no boxes when `evidence.trusted` is false
  /// (the ego-motion was unknown, so the difference means nothing).
  [[nodiscard]] std::vector<cv::Rect2d> detect(const MotionEvidence& evidence, const Frame& cur);

  [[nodiscard]] const DetectionConfig& config() const { return config_; }
  /// Diagnostics of the last detect(): the threshold used, in [0, 1] ...
  [[nodiscard]] double last_threshold() const { return threshold_; }
  /// ... the foreground after edge mask and morphology (CV_8U, 255 = moving) ...
  [[nodiscard]] const cv::Mat& foreground() const { return foreground_; }
  /// ... the straight-edge mask that was removed from it (CV_8U, 255 = masked) ...
  [[nodiscard]] const cv::Mat& edge_mask() const { return edge_mask_; }
  /// ... and the shift gate: pixels no shift of up to shift_tolerance px explains (CV_8U,
  /// 255; not computed, and stale, when the gate is off or the evidence has no warped_prev).
  [[nodiscard]] const cv::Mat& shift_gate() const { return gate_; }

 private:
  void prepare(cv::Size size);
  double histogram_threshold(const MotionEvidence& evidence);
  void build_edge_mask(const cv::Mat& source, bool source_is_edges);

  DetectionConfig config_;
  cv::Size size_{0, 0};
  double threshold_ = 0.0;
  std::vector<int> histogram_;
  void apply_shift_gate(const cv::Mat& warped_prev, const cv::Mat& cur_gray);

  cv::Mat foreground_, edge_mask_, edges_, edges_prev_, dilated_, tmp_;
  cv::Mat cur_blur_, lo_, hi_, below_, above_, gate_, gate2_, gate_kernel_;
  cv::Mat labels_, stats_, centroids_;
  cv::Mat open_kernel_, close_kernel_, cluster_kernel_, edge_tolerance_kernel_;
  // Per-label scratch, reused between frames.
  std::vector<int> offsets_, fill_;
  std::vector<cv::Point> points_;
  struct Blob {
    int x0, y0, x1, y1, count;
    int unexplained;  // pixels no small shift explains (the gate), or count without the gate
  };
  std::vector<Blob> blobs_;
};

}  // namespace egotrack
