#pragma once
/// @file warp_detail.hpp (private)
/// The pieces of the warp fits behind core/warp.hpp: the Hartley normalisation, the solve on
/// normalised points, the way back to pixel params, and Warps made from raw params. Shared by
/// src/core/warp.cpp and the estimators in src/registration/; not part of the public API.

#include <array>
#include <optional>
#include <span>

#include <Eigen/Dense>
#include <opencv2/core.hpp>

#include "egotrack/core/types.hpp"
#include "egotrack/core/warp.hpp"

namespace egotrack::detail {

/// Normalisation of the points selected by `use` (all when empty); nullopt when fewer
/// than one point or all points coincide.
std::optional<Normalisation> normalisation(std::span<const cv::Point2f> pts, std::span<const std::uint8_t> use);

/// Converts params fitted on normalised points (q_n = w_n(p_n)) back to pixel params
/// (q = w(p)). Exact for the closed families of warp.hpp. Returns false when the conversion
/// does not close (never for those models).
bool denormalise(WarpModelKind kind, int num_params, std::span<const double> params_n,
                 const Normalisation& prev, const Normalisation& cur, std::span<double> params);

/// The least-squares homography (cv::findHomography method 0) from a 9x9 grid over
/// `region` to its image under w.map.
cv::Matx33d homography_over(const Warp& w, cv::Rect2d region);

/// A Warp with the params set and H_cur_prev exact for similarity, affine and homography,
/// the identity for the others (make_warp fills it).
Warp warp_from_params(WarpModelKind model, std::span<const double> params);

/// The least-squares params of M on normalised correspondences: `each(sink)` calls
/// sink(x, y, u, v) once per used correspondence (x, y) -> (u, v), coordinates already
/// normalised. Normal equations in fixed-size matrices solved with a pivoting LDLT (no heap
/// allocation; the conditioning comes from the normalisation). nullopt when fewer than P/2
/// correspondences are used or the system is degenerate.
template <LinearWarpModel M, class Each>
[[nodiscard]] std::optional<std::array<double, M::num_params>> solve_normalised(Each&& each) {
  constexpr int P = M::num_params;
  Eigen::Matrix<double, P, P> AtA = Eigen::Matrix<double, P, P>::Zero();
  Eigen::Matrix<double, P, 1> Atb = Eigen::Matrix<double, P, 1>::Zero();
  std::array<double, P> rx{}, ry{};
  int used = 0;
  each([&](double x, double y, double u, double v) {
    ++used;
    M::design_rows(x, y, std::span<double, P>(rx), std::span<double, P>(ry));
    const Eigen::Map<const Eigen::Matrix<double, P, 1>> ex(rx.data()), ey(ry.data());
    AtA.noalias() += ex * ex.transpose() + ey * ey.transpose();
    Atb.noalias() += ex * u + ey * v;
  });
  if (2 * used < P) return std::nullopt;
  const Eigen::LDLT<Eigen::Matrix<double, P, P>> ldlt(AtA);
  if (ldlt.info() != Eigen::Success) return std::nullopt;
  // Rank check on the pivoted diagonal: normalised coordinates make the columns comparable,
  // so a tiny pivot relative to the largest means a degenerate configuration.
  const auto d = ldlt.vectorD().cwiseAbs();
  if (!(d.minCoeff() > 1e-9 * d.maxCoeff())) return std::nullopt;
  const Eigen::Matrix<double, P, 1> an = ldlt.solve(Atb);
  if (!an.allFinite()) return std::nullopt;
  std::array<double, P> out{};
  for (int j = 0; j < P; ++j) out[j] = an(j);
  return out;
}

}  // namespace egotrack::detail
