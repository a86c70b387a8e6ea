#pragma once
/// @file warp.hpp
/// Warp models that are linear in their parameters (Jung & Sukhatme's, ego-motion report Eq. 1-3,
/// plus the similarity), one templated closed-form least-squares fit over them, the homography that
/// stands in for a warp where a 3x3 matrix is needed, image warping for compensation, and the
/// registration error metric.
///
/// Every warp here maps a pixel of the previous frame to its place in the current frame
/// (`w_cur_prev`), with parameters in pixel coordinates in the order of `Warp::params`.

#include <array>
#include <cmath>
#include <concepts>
#include <cstdint>
#include <optional>
#include <span>
#include <vector>

#include <opencv2/core.hpp>

#include "egotrack/core/types.hpp"

namespace egotrack {

/// A 2-D warp model linear in its P parameters a: x' = rx(x, y) . a, y' = ry(x, y) . a,
/// where rx and ry (the model's two design rows at (x, y)) are polynomials of degree at
/// most 2 in x and y, and the family is closed under an isotropic scaling and shift of the
/// input and output coordinates (which is what lets the fit work on normalised points).
template <class M>
concept LinearWarpModel = requires(double x, double y, std::span<double, M::num_params> rx,
                                   std::span<double, M::num_params> ry) {
  { M::kind } -> std::convertible_to<WarpModelKind>;
  { M::num_params } -> std::convertible_to<int>;
  { M::design_rows(x, y, rx, ry) } -> std::same_as<void>;
  { M::identity() } -> std::same_as<std::array<double, M::num_params>>;
} && (M::num_params >= 1) && (M::num_params <= 10);

/// x' = a x - b y + tx, y' = b x + a y + ty; params (a, b, tx, ty).
struct SimilarityModel {
  static constexpr WarpModelKind kind = WarpModelKind::Similarity;
  static constexpr int num_params = 4;
  static void design_rows(double x, double y, std::span<double, 4> rx, std::span<double, 4> ry) {
    rx[0] = x, rx[1] = -y, rx[2] = 1, rx[3] = 0;
    ry[0] = y, ry[1] = x, ry[2] = 0, ry[3] = 1;
  }
  static std::array<double, 4> identity() { return {1, 0, 0, 0}; }
};

/// Affine, ego-motion report Eq. 1: x' = a0 x + a1 y + a2, y' = a3 x + a4 y + a5.
struct AffineModel {
  static constexpr WarpModelKind kind = WarpModelKind::Affine;
  static constexpr int num_params = 6;
  static void design_rows(double x, double y, std::span<double, 6> rx, std::span<double, 6> ry) {
    rx[0] = x, rx[1] = y, rx[2] = 1, rx[3] = 0, rx[4] = 0, rx[5] = 0;
    ry[0] = 0, ry[1] = 0, ry[2] = 0, ry[3] = x, ry[4] = y, ry[5] = 1;
  }
  static std::array<double, 6> identity() { return {1, 0, 0, 0, 1, 0}; }
};

/// Bilinear, ego-motion report Eq. 2: x' = a0 x + a1 y + a2 + a3 xy, y' = a4 x + a5 y + a6 + a7 xy.
struct BilinearModel {
  static constexpr WarpModelKind kind = WarpModelKind::Bilinear;
  static constexpr int num_params = 8;
  static void design_rows(double x, double y, std::span<double, 8> rx, std::span<double, 8> ry) {
    rx[0] = x, rx[1] = y, rx[2] = 1, rx[3] = x * y, rx[4] = 0, rx[5] = 0, rx[6] = 0, rx[7] = 0;
    ry[0] = 0, ry[1] = 0, ry[2] = 0, ry[3] = 0, ry[4] = x, ry[5] = y, ry[6] = 1, ry[7] = x * y;
  }
  static std::array<double, 8> identity() { return {1, 0, 0, 0, 0, 1, 0, 0}; }
};

/// Pseudo-perspective, ego-motion report Eq. 3: x' = a0 x + a1 y + a2 + a3 x^2 + a4 xy,
/// y' = a5 x + a6 y + a7 + a8 xy + a9 y^2.
struct PseudoPerspectiveModel {
  static constexpr WarpModelKind kind = WarpModelKind::PseudoPerspective;
  static constexpr int num_params = 10;
  static void design_rows(double x, double y, std::span<double, 10> rx, std::span<double, 10> ry) {
    for (int i = 0; i < 10; ++i) rx[i] = ry[i] = 0;
    rx[0] = x, rx[1] = y, rx[2] = 1, rx[3] = x * x, rx[4] = x * y;
    ry[5] = x, ry[6] = y, ry[7] = 1, ry[8] = x * y, ry[9] = y * y;
  }
  static std::array<double, 10> identity() { return {1, 0, 0, 0, 0, 0, 1, 0, 0, 0}; }
};

static_assert(LinearWarpModel<SimilarityModel> && LinearWarpModel<AffineModel> &&
              LinearWarpModel<BilinearModel> && LinearWarpModel<PseudoPerspectiveModel>);

/// Smallest number of correspondences that determines the model (P / 2, rounded up; 4 for
/// the homography).
[[nodiscard]] int min_correspondences(WarpModelKind model);

/// Isotropic normalisation p_n = scale * (p - centre) (Hartley): centre at the centroid,
/// mean distance sqrt(2) from it.
struct Normalisation {
  double cx = 0, cy = 0, scale = 1;
};

/// The map of model M with params `a` at (x, y): (rx(x, y) . a, ry(x, y) . a), through the
/// design rows, i.e. exactly the parameterisation the fits use (the same values as Warp::map
/// for M's kind, and in any coordinates the params were fitted in, pixels or normalised).
template <LinearWarpModel M>
[[nodiscard]] inline cv::Point2d model_map(const std::array<double, M::num_params>& a, double x, double y) {
  constexpr int P = M::num_params;
  std::array<double, P> rx{}, ry{};
  M::design_rows(x, y, std::span<double, P>(rx), std::span<double, P>(ry));
  double u = 0, v = 0;
  for (int j = 0; j < P; ++j) u += rx[j] * a[j], v += ry[j] * a[j];
  return {u, v};
}

// fit_params, NormalisedCorrespondences::fit / to_pixels and fit_least_squares are defined
// in the library for the four models above (explicit instantiations in src/core/warp.cpp),
// not here. Why: converting normalised params back to pixels works per WarpModelKind, so the
// fits hold for these four models only anyway, and their solver stays an internal of src/.

/// Closed-form least-squares params of model M from correspondences prev[i] -> cur[i]
/// (those with use[i] != 0, or all when `use` is empty), in pixel coordinates.
///
/// Solves the normal equations on Hartley-normalised points with a pivoting LDLT (no heap
/// allocation) and converts back. Preconditions: prev.size() == cur.size(), and use is
/// empty or of the same size. Returns nullopt when fewer than P/2 points are used or the
/// system is degenerate (e.g. all points collinear for the affine model).
template <LinearWarpModel M>
[[nodiscard]] std::optional<std::array<double, M::num_params>> fit_params(
    std::span<const cv::Point2f> prev, std::span<const cv::Point2f> cur, std::span<const std::uint8_t> use = {});

/// Correspondences normalised once, for many fits on subsets of them (iterated least
/// squares): each fit then neither renormalises nor converts back, and residuals come out
/// of the normalised coordinates (the normalisation of cur is isotropic, so a distance there
/// is the pixel distance times cur.scale). Buffers are reused across calls of set().
struct NormalisedCorrespondences {
  Normalisation prev, cur;         ///< Over all correspondences.
  std::vector<double> x, y, u, v;  ///< Normalised prev (x, y) and cur (u, v), index-aligned.

  /// Normalises prev -> cur (same sizes). False when either set has all points coincident.
  bool set(std::span<const cv::Point2f> prev_pts, std::span<const cv::Point2f> cur_pts);
  [[nodiscard]] std::size_t size() const { return x.size(); }

  /// Least-squares params of M in normalised coordinates from those with use[i] != 0
  /// (use.size() == size()). Same nullopt rules as fit_params.
  template <LinearWarpModel M>
  [[nodiscard]] std::optional<std::array<double, M::num_params>> fit(std::span<const std::uint8_t> use) const;
  /// residual[i] = |cur_i - w(prev_i)| in pixels, w given by normalised params `an` of M.
  template <LinearWarpModel M>
  void residuals(const std::array<double, M::num_params>& an, std::span<double> residual) const {
    const double to_pixels = 1.0 / cur.scale;
    for (std::size_t i = 0; i < x.size(); ++i) {
      const cv::Point2d m = model_map<M>(an, x[i], y[i]);
      const double du = m.x - u[i], dv = m.y - v[i];
      residual[i] = std::sqrt(du * du + dv * dv) * to_pixels;
    }
  }
  /// Pixel params of M from normalised ones (nullopt never for the models here).
  template <LinearWarpModel M>
  [[nodiscard]] std::optional<std::array<double, M::num_params>> to_pixels(
      const std::array<double, M::num_params>& an) const;

  /// The homography H_n (H_n(2, 2) = 1) in normalised coordinates that minimises the transfer
  /// error |cur_i - H_n(prev_i)| over those with use[i] != 0 (use.size() == size()): the
  /// normalised DLT, then Gauss-Newton steps on the transfer error (what cv::findHomography
  /// method 0 does with Levenberg-Marquardt). nullopt when fewer than 4 points are used or
  /// they are degenerate (3 collinear points determine no homography).
  [[nodiscard]] std::optional<cv::Matx33d> fit_homography(std::span<const std::uint8_t> use) const;
  /// residual[i] = |cur_i - H_n(prev_i)| in pixels (infinite where prev_i maps to infinity).
  void homography_residuals(const cv::Matx33d& H_n, std::span<double> residual) const;
  /// The pixel homography (H(2, 2) = 1) of a normalised one: T_cur^-1 H_n T_prev.
  [[nodiscard]] std::optional<cv::Matx33d> homography_to_pixels(const cv::Matx33d& H_n) const;
};

/// fit_params wrapped into a Warp. H_cur_prev is exact for the similarity and affine; for
/// bilinear and pseudo-perspective it is the least-squares homography over the bounding box
/// of the used prev points (call make_warp with the frame size for the frame's own).
template <LinearWarpModel M>
[[nodiscard]] std::optional<Warp> fit_least_squares(std::span<const cv::Point2f> prev,
                                                    std::span<const cv::Point2f> cur,
                                                    std::span<const std::uint8_t> use = {});

/// Run-time dispatch of fit_least_squares over the model; the homography is the transfer-error
/// least squares of NormalisedCorrespondences::fit_homography. Same nullopt rules.
/// `frame` (when not empty) is the grid over which the H_cur_prev of bilinear and
/// pseudo-perspective warps is fitted.
[[nodiscard]] std::optional<Warp> fit_warp(WarpModelKind model, std::span<const cv::Point2f> prev,
                                           std::span<const cv::Point2f> cur,
                                           std::span<const std::uint8_t> use = {}, cv::Size frame = {});

/// A Warp from model params, with H_cur_prev filled: exact for similarity, affine and
/// homography; for bilinear and pseudo-perspective the least-squares homography over a 9x9
/// grid of `frame` (which must then be non-empty). Params beyond num_params(model) are
/// set to 0.
[[nodiscard]] Warp make_warp(WarpModelKind model, std::span<const double> params, cv::Size frame);

/// The same warp in pixels scaled by `scale`: with S = diag(scale.x, scale.y), the result
/// maps S p to S w.map(p) (what a warp estimated on resized frames is in the input's pixels,
/// scale = FrameSequence::to_input_scale()). Exact for every model; a similarity becomes an
/// affine warp when scale.x != scale.y (the family does not close). `frame` is the grid of
/// the bilinear and pseudo-perspective H_cur_prev, in the scaled pixels (see make_warp).
/// Precondition: scale.x > 0 and scale.y > 0 (std::invalid_argument otherwise).
[[nodiscard]] Warp rescale_warp(const Warp& w, cv::Point2d scale, cv::Size frame);

/// The warp from frame a to frame c through frame b: w_c_a.map(p) = w_c_b.map(w_b_a.map(p)).
/// Exact (an affine warp) when both are similarity or affine, and a homography when both are
/// homographies or one is; bilinear and pseudo-perspective warps enter through their
/// H_cur_prev stand-in, so their composition is that homography's. `frame` is the grid of the
/// result's H_cur_prev (see make_warp).
[[nodiscard]] Warp compose_warps(const Warp& w_c_b, const Warp& w_b_a, cv::Size frame);

/// Maps a point of the current frame back to the previous one: the inverse of w.map.
/// Exact for similarity, affine and homography; Newton iteration from the H_cur_prev
/// inverse guess for bilinear and pseudo-perspective (nullopt when it does not converge).
[[nodiscard]] std::optional<cv::Point2d> inverse_map(const Warp& w_cur_prev, cv::Point2d p_cur);

/// Warps the previous frame into the current one: dst(q) = prev(w^{-1}(q)), bilinear
/// interpolation, 0 outside prev. Holds its remap buffers, reused between calls of the
/// same size (so one WarpImager per stream; not thread-safe).
class WarpImager {
 public:
  /// `prev` is CV_8U (any channel count) or CV_32F; `dst` gets prev's size and type.
  /// When `valid_mask` is given it is set to a CV_8U image, 255 where w^{-1}(q) lies inside
  /// [0, cols-1] x [0, rows-1] of prev, 0 elsewhere.
  void warp(const cv::Mat& prev, const Warp& w_cur_prev, cv::Mat& dst, cv::Mat* valid_mask = nullptr);

 private:
  void build_maps(const Warp& w_cur_prev, cv::Size size, cv::Mat* valid_mask);
  cv::Mat map_x_, map_y_;
};

/// Mean distance, pixels, between a.map(p) and b.map(p) over the grid p = (i step, j step)
/// inside `size` (the registration error metric). Precondition: step >= 1.
[[nodiscard]] double mean_grid_error(const Warp& a, const Warp& b, cv::Size size, int step = 8);
/// Median of the same distances.
[[nodiscard]] double median_grid_error(const Warp& a, const Warp& b, cv::Size size, int step = 8);

}  // namespace egotrack
