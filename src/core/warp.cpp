#include "egotrack/core/warp.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <vector>

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include "egotrack/core/statistics.hpp"
#include "core/warp_detail.hpp"

namespace egotrack {
namespace {

// A polynomial of degree <= 2 in (x, y): coefficients of 1, x, y, x^2, xy, y^2.
using Poly = std::array<double, 6>;

// Coefficients of a degree-2 polynomial from its values at small integer points (exact in
// floating point, so no conditioning issue).
template <class F>
Poly poly_of(F f) {
  const double f00 = f(0, 0), fp0 = f(1, 0), fm0 = f(-1, 0), f0p = f(0, 1), f0m = f(0, -1), fpp = f(1, 1);
  Poly c{};
  c[0] = f00;
  c[1] = 0.5 * (fp0 - fm0);
  c[3] = 0.5 * (fp0 + fm0) - f00;
  c[2] = 0.5 * (f0p - f0m);
  c[5] = 0.5 * (f0p + f0m) - f00;
  c[4] = fpp - c[0] - c[1] - c[2] - c[3] - c[5];
  return c;
}

// c(u, v) with u = s x + dx, v = s y + dy, as a polynomial in (x, y).
Poly substitute(const Poly& c, double s, double dx, double dy) {
  Poly r{};
  r[0] = c[0] + c[1] * dx + c[2] * dy + c[3] * dx * dx + c[4] * dx * dy + c[5] * dy * dy;
  r[1] = s * (c[1] + 2 * c[3] * dx + c[4] * dy);
  r[2] = s * (c[2] + c[4] * dx + 2 * c[5] * dy);
  r[3] = s * s * c[3];
  r[4] = s * s * c[4];
  r[5] = s * s * c[5];
  return r;
}

// The design rows of a model at (x, y) through the same template code the fit uses.
template <LinearWarpModel M>
void rows_of(double x, double y, double* rx, double* ry) {
  M::design_rows(x, y, std::span<double, M::num_params>(rx, M::num_params),
                 std::span<double, M::num_params>(ry, M::num_params));
}

void design_rows(WarpModelKind kind, double x, double y, double* rx, double* ry) {
  switch (kind) {
    case WarpModelKind::Similarity: rows_of<SimilarityModel>(x, y, rx, ry); return;
    case WarpModelKind::Affine: rows_of<AffineModel>(x, y, rx, ry); return;
    case WarpModelKind::Bilinear: rows_of<BilinearModel>(x, y, rx, ry); return;
    case WarpModelKind::PseudoPerspective: rows_of<PseudoPerspectiveModel>(x, y, rx, ry); return;
    case WarpModelKind::Homography: break;
  }
}

// Jacobian of w.map at p: [dx'/dx dx'/dy; dy'/dx dy'/dy].
cv::Matx22d jacobian(const Warp& w, cv::Point2d p) {
  const auto& a = w.params;
  const double x = p.x, y = p.y;
  switch (w.model) {
    case WarpModelKind::Similarity: return {a[0], -a[1], a[1], a[0]};
    case WarpModelKind::Affine: return {a[0], a[1], a[3], a[4]};
    case WarpModelKind::Bilinear: return {a[0] + a[3] * y, a[1] + a[3] * x, a[4] + a[7] * y, a[5] + a[7] * x};
    case WarpModelKind::PseudoPerspective:
      return {a[0] + 2 * a[3] * x + a[4] * y, a[1] + a[4] * x, a[5] + a[8] * y, a[6] + a[8] * x + 2 * a[9] * y};
    case WarpModelKind::Homography: {
      const double d = a[6] * x + a[7] * y + 1.0;
      const double u = a[0] * x + a[1] * y + a[2], v = a[3] * x + a[4] * y + a[5];
      return {(a[0] * d - u * a[6]) / (d * d), (a[1] * d - u * a[7]) / (d * d), (a[3] * d - v * a[6]) / (d * d),
              (a[4] * d - v * a[7]) / (d * d)};
    }
  }
  return cv::Matx22d::eye();
}

cv::Point2d apply(const cv::Matx33d& H, cv::Point2d p) {
  const double w = H(2, 0) * p.x + H(2, 1) * p.y + H(2, 2);
  return {(H(0, 0) * p.x + H(0, 1) * p.y + H(0, 2)) / w, (H(1, 0) * p.x + H(1, 1) * p.y + H(1, 2)) / w};
}

// Newton iteration for w(p) = q from the guess p. Returns false when it does not settle.
bool newton_inverse(const Warp& w, cv::Point2d q, cv::Point2d& p, int max_iters = 10, double tol = 1e-4) {
  for (int it = 0; it < max_iters; ++it) {
    const cv::Point2d r = w.map(p) - q;
    if (r.x * r.x + r.y * r.y < tol * tol) return std::isfinite(p.x) && std::isfinite(p.y);
    const cv::Matx22d J = jacobian(w, p);
    const double det = J(0, 0) * J(1, 1) - J(0, 1) * J(1, 0);
    if (!(std::abs(det) > 1e-12)) return false;
    p.x -= (J(1, 1) * r.x - J(0, 1) * r.y) / det;
    p.y -= (-J(1, 0) * r.x + J(0, 0) * r.y) / det;
  }
  const cv::Point2d r = w.map(p) - q;
  return r.x * r.x + r.y * r.y < tol * tol;
}

template <class F>
void grid_errors(const Warp& a, const Warp& b, cv::Size size, int step, F&& sink) {
  step = std::max(step, 1);
  for (int y = 0; y < size.height; y += step) {
    for (int x = 0; x < size.width; x += step) {
      const cv::Point2d d = a.map({double(x), double(y)}) - b.map({double(x), double(y)});
      sink(std::hypot(d.x, d.y));
    }
  }
}

}  // namespace

int min_correspondences(WarpModelKind model) {
  return model == WarpModelKind::Homography ? 4 : (num_params(model) + 1) / 2;
}

namespace detail {

std::optional<Normalisation> normalisation(std::span<const cv::Point2f> pts, std::span<const std::uint8_t> use) {
  double sx = 0, sy = 0;
  int n = 0;
  for (std::size_t i = 0; i < pts.size(); ++i) {
    if (!use.empty() && !use[i]) continue;
    sx += pts[i].x, sy += pts[i].y, ++n;
  }
  if (n < 1) return std::nullopt;
  Normalisation nm;
  nm.cx = sx / n, nm.cy = sy / n;
  double dist = 0;
  for (std::size_t i = 0; i < pts.size(); ++i) {
    if (!use.empty() && !use[i]) continue;
    // sqrt of the sum of squares, not std::hypot: the coordinates are far from overflow, and
    // hypot cost a third of an iterated fit (perf, bench_registration Fit/two-pass).
    const double dx = pts[i].x - nm.cx, dy = pts[i].y - nm.cy;
    dist += std::sqrt(dx * dx + dy * dy);
  }
  dist /= n;
  if (!(dist > 1e-9)) return std::nullopt;
  nm.scale = std::sqrt(2.0) / dist;
  return nm;
}

bool denormalise(WarpModelKind kind, int P, std::span<const double> an, const Normalisation& prev,
                 const Normalisation& cur, std::span<double> a) {
  // Monomial coefficients of each design column (x part, y part): the same functions in
  // normalised and pixel coordinates.
  Eigen::Matrix<double, 12, Eigen::Dynamic, 0, 12, 10> M(12, P);
  for (int j = 0; j < P; ++j) {
    auto col = [&](bool yrow) {
      return poly_of([&](double x, double y) {
        double rx[10]{}, ry[10]{};
        design_rows(kind, x, y, rx, ry);
        return yrow ? ry[j] : rx[j];
      });
    };
    const Poly px = col(false), py = col(true);
    for (int k = 0; k < 6; ++k) M(k, j) = px[k], M(6 + k, j) = py[k];
  }
  // The normalised warp as polynomials in normalised coordinates ...
  Poly X{}, Y{};
  for (int j = 0; j < P; ++j) {
    for (int k = 0; k < 6; ++k) X[k] += an[j] * M(k, j), Y[k] += an[j] * M(6 + k, j);
  }
  // ... in pixel coordinates of prev (x_n = s (x - c)), then back to pixels of cur.
  X = substitute(X, prev.scale, -prev.scale * prev.cx, -prev.scale * prev.cy);
  Y = substitute(Y, prev.scale, -prev.scale * prev.cx, -prev.scale * prev.cy);
  Eigen::Matrix<double, 12, 1> t;
  for (int k = 0; k < 6; ++k) t(k) = X[k] / cur.scale, t(6 + k) = Y[k] / cur.scale;
  t(0) += cur.cx;
  t(6) += cur.cy;
  // M has entries 0 / +-1 on distinct monomials: this solve is exact, not an ill-posed fit.
  const Eigen::Matrix<double, Eigen::Dynamic, 1, 0, 10, 1> sol = M.colPivHouseholderQr().solve(t);
  if ((M * sol - t).norm() > 1e-9 * (t.norm() + 1.0)) return false;
  for (int j = 0; j < P; ++j) a[j] = sol(j);
  return true;
}

cv::Matx33d homography_over(const Warp& w, cv::Rect2d region) {
  constexpr int n = 9;
  std::vector<cv::Point2f> src, dst;
  src.reserve(n * n), dst.reserve(n * n);
  for (int j = 0; j < n; ++j) {
    for (int i = 0; i < n; ++i) {
      const cv::Point2d p(region.x + region.width * i / (n - 1), region.y + region.height * j / (n - 1));
      src.emplace_back(p);
      dst.emplace_back(w.map(p));
    }
  }
  const cv::Mat H = cv::findHomography(src, dst, 0);
  if (H.empty()) return cv::Matx33d::eye();
  return cv::Matx33d(H);
}

Warp warp_from_params(WarpModelKind model, std::span<const double> params) {
  Warp w;
  w.model = model;
  w.params.fill(0.0);
  const int P = num_params(model);
  for (int i = 0; i < P && i < static_cast<int>(params.size()); ++i) w.params[i] = params[i];
  const auto& a = w.params;
  switch (model) {
    case WarpModelKind::Similarity: w.H_cur_prev = {a[0], -a[1], a[2], a[1], a[0], a[3], 0, 0, 1}; break;
    case WarpModelKind::Affine: w.H_cur_prev = {a[0], a[1], a[2], a[3], a[4], a[5], 0, 0, 1}; break;
    case WarpModelKind::Homography: w.H_cur_prev = {a[0], a[1], a[2], a[3], a[4], a[5], a[6], a[7], 1}; break;
    case WarpModelKind::Bilinear:
    case WarpModelKind::PseudoPerspective: w.H_cur_prev = cv::Matx33d::eye(); break;
  }
  return w;
}

}  // namespace detail

bool NormalisedCorrespondences::set(std::span<const cv::Point2f> prev_pts, std::span<const cv::Point2f> cur_pts) {
  const auto np = detail::normalisation(prev_pts, {});
  const auto nc = detail::normalisation(cur_pts, {});
  const std::size_t n = prev_pts.size();
  x.resize(n), y.resize(n), u.resize(n), v.resize(n);  // no-op once the capacity is there
  if (!np || !nc || cur_pts.size() != n) return false;
  prev = *np, cur = *nc;
  for (std::size_t i = 0; i < n; ++i) {
    x[i] = prev.scale * (prev_pts[i].x - prev.cx), y[i] = prev.scale * (prev_pts[i].y - prev.cy);
    u[i] = cur.scale * (cur_pts[i].x - cur.cx), v[i] = cur.scale * (cur_pts[i].y - cur.cy);
  }
  return true;
}

template <LinearWarpModel M>
std::optional<std::array<double, M::num_params>> fit_params(std::span<const cv::Point2f> prev,
                                                            std::span<const cv::Point2f> cur,
                                                            std::span<const std::uint8_t> use) {
  constexpr int P = M::num_params;
  if (prev.size() != cur.size() || (!use.empty() && use.size() != prev.size())) return std::nullopt;
  const auto np = detail::normalisation(prev, use);
  const auto nc = detail::normalisation(cur, use);
  if (!np || !nc) return std::nullopt;
  const auto an = detail::solve_normalised<M>([&](auto&& sink) {
    for (std::size_t i = 0; i < prev.size(); ++i) {
      if (!use.empty() && !use[i]) continue;
      sink(np->scale * (prev[i].x - np->cx), np->scale * (prev[i].y - np->cy), nc->scale * (cur[i].x - nc->cx),
           nc->scale * (cur[i].y - nc->cy));
    }
  });
  if (!an) return std::nullopt;
  std::array<double, P> a{};
  if (!detail::denormalise(M::kind, P, *an, *np, *nc, a)) return std::nullopt;
  return a;
}

template <LinearWarpModel M>
std::optional<std::array<double, M::num_params>> NormalisedCorrespondences::fit(
    std::span<const std::uint8_t> use) const {
  return detail::solve_normalised<M>([&](auto&& sink) {
    for (std::size_t i = 0; i < x.size(); ++i) {
      if (use[i]) sink(x[i], y[i], u[i], v[i]);
    }
  });
}

template <LinearWarpModel M>
std::optional<std::array<double, M::num_params>> NormalisedCorrespondences::to_pixels(
    const std::array<double, M::num_params>& an) const {
  std::array<double, M::num_params> a{};
  if (!detail::denormalise(M::kind, M::num_params, an, prev, cur, a)) return std::nullopt;
  return a;
}

// Own code instead of cv::findHomography(method 0): the same criterion (the DLT, then the
// transfer error minimised), but on the points normalised once and in fixed-size matrices,
// with no allocation; 10x faster in the iterated two-pass fit (bench_registration
// Fit/two-pass/homography: 1.10 ms -> see docs/registration.md).
std::optional<cv::Matx33d> NormalisedCorrespondences::fit_homography(std::span<const std::uint8_t> use) const {
  // The DLT: h minimises |A h| with |h| = 1, two rows per correspondence.
  Eigen::Matrix<double, 9, 9> AtA = Eigen::Matrix<double, 9, 9>::Zero();
  int used = 0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    if (!use[i]) continue;
    ++used;
    Eigen::Matrix<double, 9, 1> r1, r2;
    r1 << -x[i], -y[i], -1, 0, 0, 0, u[i] * x[i], u[i] * y[i], u[i];
    r2 << 0, 0, 0, -x[i], -y[i], -1, v[i] * x[i], v[i] * y[i], v[i];
    AtA.noalias() += r1 * r1.transpose() + r2 * r2.transpose();
  }
  if (used < 4) return std::nullopt;
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, 9, 9>> eig(AtA);
  if (eig.info() != Eigen::Success) return std::nullopt;
  // A one-dimensional null space: the second-smallest eigenvalue must stand clear of zero
  // (normalised coordinates make the scale of AtA about 1 per point).
  if (!(eig.eigenvalues()(1) > 1e-10 * used)) return std::nullopt;
  Eigen::Matrix<double, 9, 1> h = eig.eigenvectors().col(0);
  if (!(std::abs(h(8)) > 1e-9)) return std::nullopt;  // the normalised origin maps to infinity
  h /= h(8);
  // Gauss-Newton on the transfer error, params h(0..7), h(8) = 1. The DLT start is close
  // (normalised points), so a few steps settle; a step that does not lower the error ends it.
  auto cost = [&](const Eigen::Matrix<double, 9, 1>& g) {
    double c = 0;
    for (std::size_t i = 0; i < x.size(); ++i) {
      if (!use[i]) continue;
      const double w = g(6) * x[i] + g(7) * y[i] + 1.0;
      const double du = (g(0) * x[i] + g(1) * y[i] + g(2)) / w - u[i], dv = (g(3) * x[i] + g(4) * y[i] + g(5)) / w - v[i];
      c += du * du + dv * dv;
    }
    return std::isfinite(c) ? c : HUGE_VAL;
  };
  double c0 = cost(h);
  for (int it = 0; it < 5 && c0 > 0; ++it) {
    Eigen::Matrix<double, 8, 8> JtJ = Eigen::Matrix<double, 8, 8>::Zero();
    Eigen::Matrix<double, 8, 1> Jtr = Eigen::Matrix<double, 8, 1>::Zero();
    for (std::size_t i = 0; i < x.size(); ++i) {
      if (!use[i]) continue;
      const double w = h(6) * x[i] + h(7) * y[i] + 1.0;
      if (!(std::abs(w) > 1e-12)) return std::nullopt;
      const double iw = 1.0 / w;
      const double pu = (h(0) * x[i] + h(1) * y[i] + h(2)) * iw, pv = (h(3) * x[i] + h(4) * y[i] + h(5)) * iw;
      Eigen::Matrix<double, 8, 1> ju, jv;
      ju << x[i] * iw, y[i] * iw, iw, 0, 0, 0, -pu * x[i] * iw, -pu * y[i] * iw;
      jv << 0, 0, 0, x[i] * iw, y[i] * iw, iw, -pv * x[i] * iw, -pv * y[i] * iw;
      JtJ.noalias() += ju * ju.transpose() + jv * jv.transpose();
      Jtr.noalias() += ju * (pu - u[i]) + jv * (pv - v[i]);
    }
    const Eigen::LDLT<Eigen::Matrix<double, 8, 8>> ldlt(JtJ);
    if (ldlt.info() != Eigen::Success) break;
    const Eigen::Matrix<double, 8, 1> step = ldlt.solve(Jtr);
    if (!step.allFinite()) break;
    Eigen::Matrix<double, 9, 1> next = h;
    next.head<8>() -= step;
    const double c1 = cost(next);
    if (!(c1 < c0)) break;
    const bool settled = c0 - c1 <= 1e-12 * (c0 + 1e-30);
    h = next, c0 = c1;
    if (settled) break;
  }
  if (!h.allFinite()) return std::nullopt;
  return cv::Matx33d(h(0), h(1), h(2), h(3), h(4), h(5), h(6), h(7), 1.0);
}

void NormalisedCorrespondences::homography_residuals(const cv::Matx33d& H_n, std::span<double> residual) const {
  const double to_pixels = 1.0 / cur.scale;
  for (std::size_t i = 0; i < x.size(); ++i) {
    const double w = H_n(2, 0) * x[i] + H_n(2, 1) * y[i] + H_n(2, 2);
    const double du = (H_n(0, 0) * x[i] + H_n(0, 1) * y[i] + H_n(0, 2)) / w - u[i];
    const double dv = (H_n(1, 0) * x[i] + H_n(1, 1) * y[i] + H_n(1, 2)) / w - v[i];
    const double r = std::sqrt(du * du + dv * dv) * to_pixels;
    residual[i] = std::isfinite(r) ? r : HUGE_VAL;
  }
}

std::optional<cv::Matx33d> NormalisedCorrespondences::homography_to_pixels(const cv::Matx33d& H_n) const {
  const cv::Matx33d T_prev(prev.scale, 0, -prev.scale * prev.cx, 0, prev.scale, -prev.scale * prev.cy, 0, 0, 1);
  const cv::Matx33d T_cur_inv(1.0 / cur.scale, 0, cur.cx, 0, 1.0 / cur.scale, cur.cy, 0, 0, 1);
  cv::Matx33d H = T_cur_inv * H_n * T_prev;
  if (!(std::abs(H(2, 2)) > 1e-12)) return std::nullopt;
  H *= 1.0 / H(2, 2);
  for (int k = 0; k < 9; ++k) {
    if (!std::isfinite(H.val[k])) return std::nullopt;
  }
  return H;
}

template <LinearWarpModel M>
std::optional<Warp> fit_least_squares(std::span<const cv::Point2f> prev, std::span<const cv::Point2f> cur,
                                      std::span<const std::uint8_t> use) {
  const auto a = fit_params<M>(prev, cur, use);
  if (!a) return std::nullopt;
  if constexpr (M::kind == WarpModelKind::Similarity || M::kind == WarpModelKind::Affine) {
    return detail::warp_from_params(M::kind, *a);
  } else {
    // The bounding box of the used prev points stands in for the (unknown) frame.
    float x0 = 1e30f, y0 = 1e30f, x1 = -1e30f, y1 = -1e30f;
    for (std::size_t i = 0; i < prev.size(); ++i) {
      if (!use.empty() && !use[i]) continue;
      x0 = std::min(x0, prev[i].x), y0 = std::min(y0, prev[i].y);
      x1 = std::max(x1, prev[i].x), y1 = std::max(y1, prev[i].y);
    }
    Warp w = detail::warp_from_params(M::kind, *a);
    w.H_cur_prev = detail::homography_over(w, cv::Rect2d(x0, y0, std::max(x1 - x0, 1.0f), std::max(y1 - y0, 1.0f)));
    return w;
  }
}

// The fits of warp.hpp for its four models (see the comment there).
#define EGOTRACK_WARP_FITS(M)                                                                                   \
  template std::optional<std::array<double, M::num_params>> fit_params<M>(                                     \
      std::span<const cv::Point2f>, std::span<const cv::Point2f>, std::span<const std::uint8_t>);             \
  template std::optional<std::array<double, M::num_params>> NormalisedCorrespondences::fit<M>(                 \
      std::span<const std::uint8_t>) const;                                                                    \
  template std::optional<std::array<double, M::num_params>> NormalisedCorrespondences::to_pixels<M>(           \
      const std::array<double, M::num_params>&) const;                                                         \
  template std::optional<Warp> fit_least_squares<M>(std::span<const cv::Point2f>, std::span<const cv::Point2f>, \
                                                    std::span<const std::uint8_t>);
EGOTRACK_WARP_FITS(SimilarityModel)
EGOTRACK_WARP_FITS(AffineModel)
EGOTRACK_WARP_FITS(BilinearModel)
EGOTRACK_WARP_FITS(PseudoPerspectiveModel)
#undef EGOTRACK_WARP_FITS

Warp make_warp(WarpModelKind model, std::span<const double> params, cv::Size frame) {
  Warp w = detail::warp_from_params(model, params);
  if (model == WarpModelKind::Bilinear || model == WarpModelKind::PseudoPerspective) {
    const cv::Size s = frame.empty() ? cv::Size(2, 2) : frame;
    w.H_cur_prev = detail::homography_over(w, cv::Rect2d(0, 0, s.width - 1, s.height - 1));
  }
  return w;
}

Warp compose_warps(const Warp& w_c_b, const Warp& w_b_a, cv::Size frame) {
  const cv::Matx33d H_c_a = w_c_b.H_cur_prev * w_b_a.H_cur_prev;
  auto linear = [](const Warp& w) { return w.model == WarpModelKind::Affine || w.model == WarpModelKind::Similarity; };
  if (linear(w_c_b) && linear(w_b_a)) {
    const std::array<double, 6> p{H_c_a(0, 0), H_c_a(0, 1), H_c_a(0, 2), H_c_a(1, 0), H_c_a(1, 1), H_c_a(1, 2)};
    return make_warp(WarpModelKind::Affine, p, frame);
  }
  std::array<double, 8> h{};
  for (int k = 0; k < 8; ++k) h[static_cast<std::size_t>(k)] = H_c_a(k / 3, k % 3) / H_c_a(2, 2);
  return make_warp(WarpModelKind::Homography, h, frame);
}

Warp rescale_warp(const Warp& w, cv::Point2d scale, cv::Size frame) {
  if (!(scale.x > 0.0 && scale.y > 0.0)) throw std::invalid_argument("rescale_warp: the scale must be positive");
  // Substitute p = S^-1 p' into each model and multiply by S: every coefficient scales by
  // sx^(1 - i) sy^(-j) (x output) or sx^(-i) sy^(1 - j) (y output) for its term x^i y^j.
  const double sx = scale.x, sy = scale.y, rx = sx / sy, ry = sy / sx;
  auto a = w.params;
  WarpModelKind model = w.model;
  if (model == WarpModelKind::Similarity && sx != sy) {
    a = {a[0], -a[1], a[2], a[1], a[0], a[3], 0, 0, 0, 0};
    model = WarpModelKind::Affine;
  }
  switch (model) {
    case WarpModelKind::Similarity:  // sx == sy: only the translation scales
      a[2] *= sx, a[3] *= sy;
      break;
    case WarpModelKind::Affine:
      a[1] *= rx, a[2] *= sx, a[3] *= ry, a[5] *= sy;
      break;
    case WarpModelKind::Bilinear:  // x' = a0 x + a1 y + a2 + a3 xy, y' = a4 x + a5 y + a6 + a7 xy
      a[1] *= rx, a[2] *= sx, a[3] /= sy, a[4] *= ry, a[6] *= sy, a[7] /= sx;
      break;
    case WarpModelKind::PseudoPerspective:  // ... + a3 x^2 + a4 xy, ... + a8 xy + a9 y^2
      a[1] *= rx, a[2] *= sx, a[3] /= sx, a[4] /= sy, a[5] *= ry, a[7] *= sy, a[8] /= sx, a[9] /= sy;
      break;
    case WarpModelKind::Homography:  // S H S^-1, still 1 at (2, 2)
      a[1] *= rx, a[2] *= sx, a[3] *= ry, a[5] *= sy, a[6] /= sx, a[7] /= sy;
      break;
  }
  return make_warp(model, std::span<const double>(a.data(), static_cast<std::size_t>(num_params(model))), frame);
}

std::optional<Warp> fit_warp(WarpModelKind model, std::span<const cv::Point2f> prev, std::span<const cv::Point2f> cur,
                             std::span<const std::uint8_t> use, cv::Size frame) {
  auto finish = [&](auto params) -> std::optional<Warp> {
    if (!params) return std::nullopt;
    if (!frame.empty()) return make_warp(model, *params, frame);
    return detail::warp_from_params(model, *params);
  };
  switch (model) {
    case WarpModelKind::Similarity: return finish(fit_params<SimilarityModel>(prev, cur, use));
    case WarpModelKind::Affine: return finish(fit_params<AffineModel>(prev, cur, use));
    case WarpModelKind::Bilinear:
      if (frame.empty()) return fit_least_squares<BilinearModel>(prev, cur, use);
      return finish(fit_params<BilinearModel>(prev, cur, use));
    case WarpModelKind::PseudoPerspective:
      if (frame.empty()) return fit_least_squares<PseudoPerspectiveModel>(prev, cur, use);
      return finish(fit_params<PseudoPerspectiveModel>(prev, cur, use));
    case WarpModelKind::Homography: {
      if (prev.size() != cur.size() || (!use.empty() && use.size() != prev.size())) return std::nullopt;
      std::vector<cv::Point2f> p, c;
      p.reserve(prev.size()), c.reserve(prev.size());
      for (std::size_t i = 0; i < prev.size(); ++i) {
        if (!use.empty() && !use[i]) continue;
        p.push_back(prev[i]), c.push_back(cur[i]);
      }
      NormalisedCorrespondences points;
      if (p.size() < 4 || !points.set(p, c)) return std::nullopt;
      const std::vector<std::uint8_t> all(p.size(), 1);
      const auto H_n = points.fit_homography(all);
      const auto h = H_n ? points.homography_to_pixels(*H_n) : std::nullopt;
      if (!h) return std::nullopt;
      const std::array<double, 8> a{(*h)(0, 0), (*h)(0, 1), (*h)(0, 2), (*h)(1, 0),
                                    (*h)(1, 1), (*h)(1, 2), (*h)(2, 0), (*h)(2, 1)};
      return detail::warp_from_params(model, a);
    }
  }
  return std::nullopt;
}

std::optional<cv::Point2d> inverse_map(const Warp& w, cv::Point2d q) {
  switch (w.model) {
    case WarpModelKind::Similarity:
    case WarpModelKind::Affine:
    case WarpModelKind::Homography: {
      const cv::Matx33d Hinv = w.H_cur_prev.inv();
      const double d = Hinv(2, 0) * q.x + Hinv(2, 1) * q.y + Hinv(2, 2);
      if (!(std::abs(d) > 1e-12)) return std::nullopt;
      return apply(Hinv, q);
    }
    case WarpModelKind::Bilinear:
    case WarpModelKind::PseudoPerspective: {
      cv::Point2d p = apply(w.H_cur_prev.inv(), q);
      if (!std::isfinite(p.x) || !std::isfinite(p.y)) p = q;
      if (!newton_inverse(w, q, p, 20, 1e-9)) return std::nullopt;
      return p;
    }
  }
  return std::nullopt;
}

void WarpImager::build_maps(const Warp& w, cv::Size size, cv::Mat* valid_mask) {
  map_x_.create(size, CV_32FC1);
  map_y_.create(size, CV_32FC1);
  if (valid_mask) valid_mask->create(size, CV_8UC1);
  const cv::Matx33d Hinv = w.H_cur_prev.inv();
  const double xmax = size.width - 1, ymax = size.height - 1;
  for (int y = 0; y < size.height; ++y) {
    auto* mx = map_x_.ptr<float>(y);
    auto* my = map_y_.ptr<float>(y);
    auto* mv = valid_mask ? valid_mask->ptr<std::uint8_t>(y) : nullptr;
    cv::Point2d p = apply(Hinv, {0.0, double(y)});
    for (int x = 0; x < size.width; ++x) {
      const cv::Point2d q(x, y);
      // The previous pixel's solution is a closer start than the homography guess once the
      // row is under way; fall back to the homography when Newton does not settle.
      bool ok = newton_inverse(w, q, p, 4, 1e-3);
      if (!ok) {
        p = apply(Hinv, q);
        ok = newton_inverse(w, q, p, 10, 1e-3);
      }
      if (!ok) {
        mx[x] = my[x] = -1.0f;
        if (mv) mv[x] = 0;
        p = apply(Hinv, q);
        continue;
      }
      mx[x] = static_cast<float>(p.x);
      my[x] = static_cast<float>(p.y);
      if (mv) mv[x] = (p.x >= 0 && p.x <= xmax && p.y >= 0 && p.y <= ymax) ? 255 : 0;
    }
  }
}

void WarpImager::warp(const cv::Mat& prev, const Warp& w, cv::Mat& dst, cv::Mat* valid_mask) {
  const cv::Size size = prev.size();
  const double xmax = size.width - 1, ymax = size.height - 1;
  switch (w.model) {
    case WarpModelKind::Similarity:
    case WarpModelKind::Affine: {
      const cv::Matx23d A(w.H_cur_prev(0, 0), w.H_cur_prev(0, 1), w.H_cur_prev(0, 2), w.H_cur_prev(1, 0),
                          w.H_cur_prev(1, 1), w.H_cur_prev(1, 2));
      cv::warpAffine(prev, dst, A, size, cv::INTER_LINEAR, cv::BORDER_CONSTANT, cv::Scalar::all(0));
      break;
    }
    case WarpModelKind::Homography:
      cv::warpPerspective(prev, dst, w.H_cur_prev, size, cv::INTER_LINEAR, cv::BORDER_CONSTANT, cv::Scalar::all(0));
      break;
    case WarpModelKind::Bilinear:
    case WarpModelKind::PseudoPerspective:
      build_maps(w, size, valid_mask);
      cv::remap(prev, dst, map_x_, map_y_, cv::INTER_LINEAR, cv::BORDER_CONSTANT, cv::Scalar::all(0));
      return;  // the mask came with the maps
  }
  if (!valid_mask) return;
  valid_mask->create(size, CV_8UC1);
  // The valid region of a projective warp is the image of prev's rectangle: a convex
  // quadrilateral when no corner crosses the horizon. Filling it costs far less than
  // warping a constant image.
  constexpr int shift = 8;
  std::array<cv::Point, 4> quad;
  bool convex = true;
  const std::array<cv::Point2d, 4> corners{cv::Point2d(0, 0), cv::Point2d(xmax, 0), cv::Point2d(xmax, ymax),
                                           cv::Point2d(0, ymax)};
  for (int i = 0; i < 4; ++i) {
    const auto& H = w.H_cur_prev;
    const double d = H(2, 0) * corners[i].x + H(2, 1) * corners[i].y + H(2, 2);
    if (!(d > 1e-9)) convex = false;
    const cv::Point2d q = apply(H, corners[i]);
    if (!(std::abs(q.x) < 1e6 && std::abs(q.y) < 1e6)) convex = false;
    quad[i] = cv::Point(cvRound(q.x * (1 << shift)), cvRound(q.y * (1 << shift)));
  }
  if (convex) {
    valid_mask->setTo(0);
    cv::fillConvexPoly(*valid_mask, quad.data(), 4, cv::Scalar(255), cv::LINE_8, shift);
    return;
  }
  const cv::Matx33d Hinv = w.H_cur_prev.inv();
  for (int y = 0; y < size.height; ++y) {
    auto* mv = valid_mask->ptr<std::uint8_t>(y);
    for (int x = 0; x < size.width; ++x) {
      const cv::Point2d p = apply(Hinv, {double(x), double(y)});
      // The source is real only when H maps it forward with a positive depth.
      const auto& H = w.H_cur_prev;
      const double d = H(2, 0) * p.x + H(2, 1) * p.y + H(2, 2);
      mv[x] = (d > 0 && p.x >= 0 && p.x <= xmax && p.y >= 0 && p.y <= ymax) ? 255 : 0;
    }
  }
}

double mean_grid_error(const Warp& a, const Warp& b, cv::Size size, int step) {
  double sum = 0;
  int n = 0;
  grid_errors(a, b, size, step, [&](double e) { sum += e, ++n; });
  return n ? sum / n : 0.0;
}

double median_grid_error(const Warp& a, const Warp& b, cv::Size size, int step) {
  std::vector<double> e;
  grid_errors(a, b, size, step, [&](double v) { e.push_back(v); });
  return median(e);
}

}  // namespace egotrack
