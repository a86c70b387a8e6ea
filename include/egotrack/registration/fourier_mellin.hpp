#pragma once
/// @file fourier_mellin.hpp
/// Thoduka et al.'s Fourier-Mellin similarity registration (3.I; after Reddy & Chatterji): rotation
/// and scale from phase correlation of the log-polar Fourier magnitudes, translation from phase
/// correlation of the de-rotated frames, then an optional refinement from patch-wise phase
/// correlation. Needs no features, survives large steps; see docs/fourier_mellin.md.

#include <cstdint>
#include <memory>
#include <span>
#include <string_view>
#include <vector>

#include <opencv2/core.hpp>

#include "egotrack/registration/config.hpp"
#include "egotrack/registration/estimator.hpp"
#include "egotrack/core/types.hpp"

namespace egotrack {

/// A phase-correlation peak: the shift that maps image a onto image b
/// (b(x) ~ a(x - shift)) and its strength.
struct PhasePeak {
  cv::Point2d shift;      ///< Sub-pixel shift, pixels, in [-size/2, size/2).
  double response = 0.0;  ///< Correlation mass in the 3x3 around the peak, in [0, 1].
  /// Peak height above the surface's mean in units of its standard deviation: how far the
  /// peak stands out of the noise floor. The surface of two unrelated images is close to
  /// Gaussian noise, whose largest of N values lies near sqrt(2 ln N) (4.4 at 160x120).
  double significance = 0.0;
};

/// Phase correlation of images of one fixed size on buffers allocated once.
///
/// cv::phaseCorrelate allocates its spectra on every call; this keeps them (see
/// DESIGN.md "Performance budget"). Not thread-safe; one instance per thread.
class PhaseCorrelator {
 public:
  /// How the image is tapered before the transform.
  enum class Window : std::uint8_t {
    None,
    Hann,         ///< Separable Hann (as cv::createHanningWindow, without its square root).
    HannColumns,  ///< Hann along x only (the periodic angle axis of a log-polar image is y).
    Radial,       ///< Hann in the distance from the centre: rotation-invariant, so the
                  ///< window's own spectrum adds no peaks at multiples of 90 degrees.
  };
  /// Precondition: size is at least 2x2 (else InputError). `whitening` is the exponent of
  /// the cross-power normalisation, C / |C|^whitening: 1 = phase correlation (sharpest
  /// peak), 0 = plain cross-correlation (least sensitive to faint fixed patterns).
  explicit PhaseCorrelator(cv::Size size, Window window = Window::Hann, double whitening = 1.0);
  [[nodiscard]] cv::Size size() const { return size_; }
  /// Replaces the window by `window` (CV_32F, size()).
  void set_window(const cv::Mat& window);
  /// The complex spectrum (CV_32FC2) of the zero-mean, windowed image `img` (CV_32F, size()).
  void spectrum(const cv::Mat& img, cv::Mat& spec);
  /// The spectrum() of the image turned by 180 degrees (cv::flip(img, out, -1)), from the
  /// spectrum of the image: e^{j 2 pi (k/W + l/H)} conj(F(k, l)), no transform needed
  /// (every window here is symmetric under the flip).
  void flipped_spectrum(const cv::Mat& spec, cv::Mat& out) const;
  /// The peak of the phase correlation of two spectra from spectrum(): the shift of b
  /// relative to a, refined to sub-pixel precision from the peak's neighbours in x and y.
  [[nodiscard]] PhasePeak correlate(const cv::Mat& spec_a, const cv::Mat& spec_b);
  /// The strongest peaks.size() peaks, strongest first, each found after blanking a
  /// (2 suppress + 1)^2 neighbourhood around the previous ones; returns how many were found.
  int correlate_peaks(const cv::Mat& spec_a, const cv::Mat& spec_b, std::span<PhasePeak> peaks, int suppress = 3);
  /// The correlation surface of the last correlate call (CV_32F, size(), shift 0 at (0, 0);
  /// peaks found by correlate_peaks are blanked), for diagnostics.
  [[nodiscard]] const cv::Mat& surface() const { return surface_; }
  /// spectrum() of both, then correlate().
  [[nodiscard]] PhasePeak correlate_images(const cv::Mat& a, const cv::Mat& b);

 private:
  cv::Size size_;
  float whitening_ = 1.0f;
  std::vector<cv::Vec2f> ramp_x_, ramp_y_;  // e^{j 2 pi k / W}, e^{j 2 pi l / H}
  cv::Mat window_, tmp_, spec_a_, spec_b_, cps_, surface_;
};

/// Fourier-Mellin estimator (`--estimator fourier-mellin`). Output: a Similarity warp
/// (params a, b, tx, ty with x' = a x - b y + tx, y' = b x + a y + ty) mapping prev -> cur,
/// H_cur_prev filled; EgoMotion::confidence is the translation peak response and ok is false
/// (identity warp, message) for a uniform frame or a peak below `min_peak`.
///
/// Rotation is recovered in (-180, 180] degrees when `resolve_180` is on, else in (-90, 90];
/// scale within the range the log-polar image covers (about x0.5 to x2).
/// Buffers are allocated on the first frame (and when the frame size changes) and reused.
class FourierMellinEstimator final : public EgoMotionEstimator {
 public:
  /// Throws ConfigError for an invalid configuration (validate(EstimatorConfig)).
  explicit FourierMellinEstimator(const FourierMellinConfig& config);
  ~FourierMellinEstimator() override;
  FourierMellinEstimator(const FourierMellinEstimator&) = delete;
  FourierMellinEstimator& operator=(const FourierMellinEstimator&) = delete;

  /// Precondition: prev and cur have grey images of the same size, at least 32x32.
  /// Throws InputError when the sizes differ or are too small.
  [[nodiscard]] EgoMotion estimate(const Frame& prev, const Frame& cur) override;
  [[nodiscard]] std::string_view name() const override { return "fourier-mellin"; }
  [[nodiscard]] const FourierMellinConfig& config() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// A similarity Warp (model Similarity) with H_cur_prev filled, from a, b, tx, ty.
[[nodiscard]] Warp make_similarity(double a, double b, double tx, double ty);

/// The Fourier-Mellin estimator for `config.fourier_mellin` (config.kind and model are
/// ignored: it always fits a similarity). Throws ConfigError for a bad config.
[[nodiscard]] std::unique_ptr<EgoMotionEstimator> make_fourier_mellin_estimator(const EstimatorConfig& config);

}  // namespace egotrack
