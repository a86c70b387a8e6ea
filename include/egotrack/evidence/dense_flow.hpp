#pragma once
/// @file evidence/dense_flow.hpp
/// Dense optical flow on reused buffers (OpenCV's DIS), with what a measurement model needs
/// around it: the backward flow and a per-pixel forward-backward consistency error, a texture
/// measure, and a robust noise level of the flow's magnitude. One DenseFlow per stream; the
/// mono residual-flow evidence (flow_evidence.hpp) runs on it, and so can any other stage
/// that needs dense flow.

#include <array>
#include <cstdint>
#include <memory>
#include <string_view>
#include <utility>

#include <opencv2/core.hpp>

#include "egotrack/core/enum_names.hpp"

namespace egotrack {

/// OpenCV's DIS presets (cv::DISOpticalFlow::PRESET_*): more refinement costs time.
enum class DisPreset : std::uint8_t {
  Ultrafast,  ///< PRESET_ULTRAFAST.
  Fast,       ///< PRESET_FAST.
  Medium,     ///< PRESET_MEDIUM.
};
template <>
struct EnumNames<DisPreset> {
  static constexpr std::string_view what = "evidence.flow.preset";
  static constexpr std::array<std::pair<DisPreset, std::string_view>, 3> names{
      {{DisPreset::Ultrafast, "ultrafast"}, {DisPreset::Fast, "fast"}, {DisPreset::Medium, "medium"}}};
};

/// Dense flow from one grey image to another, every buffer reused once the size is fixed.
///
/// Not thread-safe; one instance per stream.
class DenseFlow {
 public:
  /// `finest_scale` >= 0 overrides the preset's finest pyramid level (0 = full resolution),
  /// `patch_stride` > 0 the preset's spacing of the patches (pixels; at most the patch size, 8).
  explicit DenseFlow(DisPreset preset = DisPreset::Ultrafast, int finest_scale = -1, int patch_stride = 0);
  ~DenseFlow();
  DenseFlow(DenseFlow&&) noexcept;
  DenseFlow& operator=(DenseFlow&&) noexcept;
  DenseFlow(const DenseFlow&) = delete;
  DenseFlow& operator=(const DenseFlow&) = delete;

  /// The flow from `from` to `to` (CV_32FC2, `from`'s pixel p moves to p + flow(p)); with
  /// `backward` also the flow from `to` to `from` (backward()). Both CV_8UC1 of one size
  /// (throws InputError otherwise). Each call starts from zero flow, not from the last field.
  /// The reference stays valid until the next call.
  const cv::Mat& compute(const cv::Mat& from, const cv::Mat& to, bool backward);

  /// The last forward flow (empty before the first call).
  [[nodiscard]] const cv::Mat& forward() const;
  /// The last backward flow (empty unless the last call asked for it).
  [[nodiscard]] const cv::Mat& backward() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// Forward-backward consistency, pixels: |f(p) + b(p + f(p))|, b read at the nearest pixel;
/// +inf where p + f(p) leaves the image. `err` becomes CV_32F of the flow's size. A pixel whose
/// flow is right has an error near 0; occlusions and flow that DIS made up do not.
void forward_backward_error(const cv::Mat& forward, const cv::Mat& backward, cv::Mat& err);

/// A texture measure per pixel: the mean gradient magnitude (Sobel / 8, grey levels per pixel)
/// over a `window` x `window` box, CV_32F. DIS matches patches, so a patch needs texture for
/// its flow to be measured rather than filled in. `scratch` is reused.
void patch_texture(const cv::Mat& gray, int window, cv::Mat& texture, cv::Mat& scratch);

/// The RMS image gradient in the weakest direction over a `window` x `window` box (the square
/// root of the smaller eigenvalue of the mean structure tensor, Sobel / 8 derivatives, grey
/// levels per pixel), CV_32F. Unlike patch_texture it is near 0 on a straight edge, where a
/// patch's flow along the edge is not measured (the aperture problem); borders replicated
/// (cv::cornerMinEigenVal, rescaled). `scratch` is reused.
void weakest_gradient(const cv::Mat& gray, int window, cv::Mat& gradient, cv::Mat& scratch);

/// The `quantile` of |flow| over the pixels where `mask` is non-zero (all pixels when `mask`
/// is empty), read from a histogram of `bin` pixels up to `max_magnitude`: a robust noise
/// level of the flow when most pixels are background. 0 when no pixel counts.
[[nodiscard]] double flow_magnitude_quantile(const cv::Mat& flow, const cv::Mat& mask, double quantile, double bin = 0.02,
                                             double max_magnitude = 16.0);

}  // namespace egotrack
