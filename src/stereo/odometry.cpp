#include "egotrack/stereo/odometry.hpp"

#include <algorithm>
#include <cmath>
#include <random>

#include <Eigen/Dense>
#include <fmt/format.h>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/video/tracking.hpp>

#include "egotrack/core/error.hpp"

namespace egotrack {
namespace {

/// The two rows of Eq. 7 for one point, unknowns (tx, ty, tz, wx, wy, wz) of the rigid motion
/// X_prev = R(w) X_cur + t (see the header for the relation to Min & Huang's V, W).
/// With x, y relative to the principal point and f the focal length (fx, fy separately):
///   u = (fx tx - x' tz) / Z - wx x' y / fy + wy (fx + x' x / fx) - wz fx y / fy
///   v = (fy ty - y' tz) / Z - wx (fy + y' y / fy) + wy y' x / fx + wz fy x / fx
/// where x' = x + u, y' = y + v in the discrete form and x' = x, y' = y in the instantaneous one.
void eq7_rows(const FlowPoint& p, double fx, double fy, double cx, double cy, bool discrete, double* a0, double* a1,
              double& b0, double& b1) {
  const double x = p.cur.x - cx, y = p.cur.y - cy;
  const double u = p.prev.x - p.cur.x, v = p.prev.y - p.cur.y;
  const double xp = discrete ? x + u : x, yp = discrete ? y + v : y;
  const double iz = 1.0 / p.depth;
  a0[0] = fx * iz, a0[1] = 0, a0[2] = -xp * iz;
  a0[3] = -xp * y / fy, a0[4] = fx + xp * x / fx, a0[5] = -fx * y / fy;
  a1[0] = 0, a1[1] = fy * iz, a1[2] = -yp * iz;
  a1[3] = -(fy + yp * y / fy), a1[4] = yp * x / fx, a1[5] = fy * x / fx;
  b0 = u, b1 = v;
}

/// One point's two rows of Eq. 7 and right-hand side, computed once per frame: the RANSAC
/// scores every point under every sample.
struct Eq7Rows {
  double a0[6], a1[6], b0, b1;
};

/// Flow residual (pixels) of a point under the linearised motion.
double eq7_residual(const Eq7Rows& e, const cv::Vec6d& m) {
  double r0 = -e.b0, r1 = -e.b1;
  for (int k = 0; k < 6; ++k) r0 += e.a0[k] * m[k], r1 += e.a1[k] * m[k];
  return std::sqrt(r0 * r0 + r1 * r1);  // not std::hypot: RANSAC calls this per point per sample
}

/// Flow residual (pixels) of a point under the exact rigid motion.
double rigid_residual(const FlowPoint& p, const cv::Matx33d& R, const cv::Vec3d& t, const cv::Matx33d& K) {
  const cv::Vec3d ray((p.cur.x - K(0, 2)) / K(0, 0), (p.cur.y - K(1, 2)) / K(1, 1), 1.0);
  const cv::Vec3d X = R * (ray * p.depth) + t;
  if (X[2] <= 1e-9) return 1e9;
  const double x = K(0, 0) * X[0] / X[2] + K(0, 2), y = K(1, 1) * X[1] / X[2] + K(1, 2);
  const double ex = x - p.prev.x, ey = y - p.prev.y;
  return std::sqrt(ex * ex + ey * ey);
}

}  // namespace

StereoMotion motion_between(const CameraPose& prev, const CameraPose& cur) {
  StereoMotion m;
  m.ok = true;
  m.R_prev_cur = prev.R_world_cam.t() * cur.R_world_cam;
  m.t_prev_cur = prev.R_world_cam.t() * (cur.centre - prev.centre);
  m.V = m.t_prev_cur;
  m.W = rotation_vector(m.R_prev_cur);
  return m;
}

MotionError motion_error(const StereoMotion& estimate, const StereoMotion& truth) {
  MotionError e;
  const double dv = cv::norm(estimate.V - truth.V), nv = cv::norm(truth.V);
  const double dw = cv::norm(estimate.W - truth.W), nw = cv::norm(truth.W);
  e.translation = nv > 0 ? dv / nv : (dv > 0 ? HUGE_VAL : 0.0);
  e.rotation = nw > 0 ? dw / nw : (dw > 0 ? HUGE_VAL : 0.0);
  e.rotation_deg = dw * 180.0 / CV_PI;
  return e;
}

namespace {

// Scales the columns of [A | b] to comparable size (translation ~ f/Z, rotation ~ f) so the
// rank decision does not depend on the units, then solves by column-pivoting QR.
template <int Rows>
std::optional<cv::Vec6d> solve_scaled(Eigen::Matrix<double, Rows, 6, Eigen::RowMajor>& A,
                                      const Eigen::Matrix<double, Rows, 1>& b) {
  Eigen::Matrix<double, 6, 1> scale;
  for (int k = 0; k < 6; ++k) {
    const double s = A.col(k).norm();
    if (!(s > 0)) return std::nullopt;
    scale[k] = 1.0 / s;
    A.col(k) *= scale[k];
  }
  Eigen::ColPivHouseholderQR<Eigen::Matrix<double, Rows, 6>> qr(A);  // (column-major copy)
  qr.setThreshold(1e-9);
  if (qr.rank() < 6) return std::nullopt;
  const Eigen::Matrix<double, 6, 1> x = qr.solve(b).cwiseProduct(scale);
  if (!x.allFinite()) return std::nullopt;
  return cv::Vec6d(x[0], x[1], x[2], x[3], x[4], x[5]);
}

template <int Rows>
std::optional<cv::Vec6d> solve_eq7_rows(const std::vector<FlowPoint>& points, const cv::Matx33d& K, bool discrete,
                                        const std::vector<int>* subset, int n) {
  const double fx = K(0, 0), fy = K(1, 1), cx = K(0, 2), cy = K(1, 2);
  // Row-major, so each point's two rows are written in place through their data pointers.
  Eigen::Matrix<double, Rows, 6, Eigen::RowMajor> A(2 * n, 6);
  Eigen::Matrix<double, Rows, 1> b(2 * n);
  for (int i = 0; i < n; ++i) {
    const FlowPoint& p = points[static_cast<std::size_t>(subset ? (*subset)[static_cast<std::size_t>(i)] : i)];
    double b0 = 0, b1 = 0;
    eq7_rows(p, fx, fy, cx, cy, discrete, A.row(2 * i).data(), A.row(2 * i + 1).data(), b0, b1);
    b[2 * i] = b0, b[2 * i + 1] = b1;
  }
  return solve_scaled<Rows>(A, b);
}

}  // namespace

std::optional<cv::Vec6d> solve_eq7(const std::vector<FlowPoint>& points, const cv::Matx33d& K, bool discrete,
                                   const std::vector<int>* subset) {
  const int n = subset ? static_cast<int>(subset->size()) : static_cast<int>(points.size());
  if (n < 3) return std::nullopt;
  // The RANSAC's minimal samples (3 points, a 6x6 system) in fixed-size matrices: no heap
  // allocation per sample.
  if (n == 3) return solve_eq7_rows<6>(points, K, discrete, subset, n);
  return solve_eq7_rows<Eigen::Dynamic>(points, K, discrete, subset, n);
}

struct StereoOdometry::Impl {
  StereoConfig config;
  StereoCalib calib;
  std::mt19937 rng;
  std::vector<cv::Point2f> corners, tracked, back;
  // Lucas-Kanade pyramids (with derivatives) of the current and the previous frame: each frame's
  // is built once, and the current one is the next call's previous one.
  std::vector<cv::Mat> cur_pyramid, prev_pyramid;
  bool prev_pyramid_ok = false;
  std::vector<uchar> status, status_back;
  std::vector<float> err;
  cv::Mat mask;
  std::vector<FlowPoint> points;
  std::vector<Eq7Rows> rows;  // points' Eq. 7 rows
  std::vector<std::uint8_t> inlier_mask;
  std::vector<int> sample, inlier_index, pool;
  std::vector<cv::Point3d> object;
  std::vector<cv::Point2d> image;
  StereoMotion motion;

  Impl(const StereoConfig& c, const StereoCalib& k) : config((validate(c), c)), calib(k), rng(c.vo_seed) {}

  /// Whether pyramid level 0 holds `image` (a full comparison: ~0.1 ms at 640x480, and no
  /// contract on which frame the caller passes as the previous one).
  static bool same_image(const std::vector<cv::Mat>& pyramid, const cv::Mat& image) {
    if (pyramid.empty() || pyramid[0].size() != image.size() || pyramid[0].type() != image.type()) return false;
    return cv::norm(pyramid[0], image, cv::NORM_INF) == 0;
  }

  bool on_ground(const FlowPoint& p) const {
    // Min & Huang Eq. 8 in our axes (y down): a ground point at depth Z lies at camera height
    // Y_g = (H - Z sin(theta)) / cos(theta) for a camera tilted down by theta.
    const double th = config.camera_tilt_deg * CV_PI / 180.0;
    const double Y = (p.cur.y - calib.K(1, 2)) / calib.K(1, 1) * p.depth;
    const double Yg = (config.camera_height - p.depth * std::sin(th)) / std::cos(th);
    return std::abs(Y - Yg) < config.ground_tolerance;
  }

  int count_inliers(const cv::Vec6d& m, std::vector<int>& out) const {
    out.clear();
    for (int i = 0; i < static_cast<int>(rows.size()); ++i) {
      if (eq7_residual(rows[static_cast<std::size_t>(i)], m) < config.vo_threshold) out.push_back(i);
    }
    return static_cast<int>(out.size());
  }

  void detect(const cv::Mat& gray, const cv::Mat& disparity) {
    motion = StereoMotion{};
    points.clear();
    inlier_mask.clear();
    cv::compare(disparity, 0.0, mask, cv::CMP_GT);  // corners only where there is depth
    cv::goodFeaturesToTrack(gray, corners, config.vo_corners, config.vo_quality, config.vo_min_distance, mask, 3, true, 0.04);
    motion.corners = static_cast<int>(corners.size());
  }

  void add_point(const cv::Point2f& cur, const cv::Point2f& prev, const cv::Mat& disparity) {
    const float w = static_cast<float>(disparity.cols - 1), h = static_cast<float>(disparity.rows - 1);
    if (!(prev.x >= 0 && prev.y >= 0 && prev.x <= w && prev.y <= h)) return;
    const float d = disparity.at<float>(cvRound(cur.y), cvRound(cur.x));
    if (!(d > 0)) return;
    FlowPoint p{cv::Point2d(cur), cv::Point2d(prev), calib.depth(d)};
    if (config.vo_ground_only && !on_ground(p)) return;
    points.push_back(p);
  }

  const StereoMotion& estimate(const cv::Mat& gray, const cv::Mat& disparity, const cv::Mat& flow) {
    if (gray.type() != CV_8UC1 || disparity.type() != CV_32F || flow.type() != CV_32FC2) {
      throw InputError("stereo odometry: expected an 8-bit grey frame, a CV_32F disparity and a CV_32FC2 flow");
    }
    if (gray.size() != disparity.size() || gray.size() != flow.size()) {
      throw InputError("stereo odometry: frame, disparity and flow differ in size");
    }
    detect(gray, disparity);
    for (const auto& c : corners) {
      // The dense flow is sampled at the pixel; the point is the pixel centre.
      const cv::Point2f at(static_cast<float>(cvRound(c.x)), static_cast<float>(cvRound(c.y)));
      const cv::Vec2f f = flow.at<cv::Vec2f>(cvRound(c.y), cvRound(c.x));
      add_point(at, at + cv::Point2f(f[0], f[1]), disparity);
    }
    return solve();
  }

  const StereoMotion& estimate_tracked(const cv::Mat& gray, const cv::Mat& disparity, const cv::Mat& prev) {
    if (gray.type() != CV_8UC1 || disparity.type() != CV_32F || prev.type() != CV_8UC1) {
      throw InputError("stereo odometry: expected 8-bit grey frames and a CV_32F disparity");
    }
    if (gray.size() != disparity.size() || gray.size() != prev.size()) {
      throw InputError("stereo odometry: frames and disparity differ in size");
    }
    detect(gray, disparity);
    const cv::Size win(config.vo_klt_window, config.vo_klt_window);
    const int levels = config.vo_klt_levels;
    // calcOpticalFlowPyrLK on images builds both pyramids per call (four per frame for the
    // two passes); given pyramids with derivatives it computes the same (OpenCV builds them
    // with the same function, borders and Scharr derivatives). The previous frame's pyramid is
    // the last call's current one unless the caller passes another previous frame.
    if (!prev_pyramid_ok || !same_image(prev_pyramid, prev)) {
      cv::buildOpticalFlowPyramid(prev, prev_pyramid, win, levels, true);
    }
    cv::buildOpticalFlowPyramid(gray, cur_pyramid, win, levels, true);
    if (!corners.empty()) {
      const cv::TermCriteria crit(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 30, 0.01);
      cv::calcOpticalFlowPyrLK(cur_pyramid, prev_pyramid, corners, tracked, status, err, win, levels, crit);
      // Forward-backward check: keep the tracks that come back where they started.
      back = corners;
      cv::calcOpticalFlowPyrLK(prev_pyramid, cur_pyramid, tracked, back, status_back, err, win, levels, crit,
                               cv::OPTFLOW_USE_INITIAL_FLOW);
      const double max_fb2 = config.vo_max_fb_error * config.vo_max_fb_error;
      for (std::size_t i = 0; i < corners.size(); ++i) {
        if (!status[i] || !status_back[i]) continue;
        const cv::Point2f e = back[i] - corners[i];
        if (e.dot(e) > max_fb2) continue;
        add_point(corners[i], tracked[i], disparity);
      }
    }
    std::swap(cur_pyramid, prev_pyramid);  // buffers swap too: no allocation next frame
    prev_pyramid_ok = true;
    return solve();
  }

  const StereoMotion& solve() {
    const cv::Matx33d& K = calib.K;
    motion.points = static_cast<int>(points.size());
    inlier_mask.assign(points.size(), 0);
    if (motion.points < config.vo_min_points) {
      motion.message = fmt::format("{} points with depth and flow, need {}", motion.points, config.vo_min_points);
      return motion;
    }

    // RANSAC over minimal 3-point samples (6 equations, 6 unknowns). With vo_ground_seed the
    // samples come from the ground points (Min & Huang's static points), so a large textured
    // moving object cannot propose the winning motion; the inliers are counted over all points.
    pool.clear();
    if (config.vo_ground_seed && !config.vo_ground_only) {
      for (int i = 0; i < motion.points; ++i) {
        if (on_ground(points[static_cast<std::size_t>(i)])) pool.push_back(i);
      }
    }
    if (static_cast<int>(pool.size()) < 6) {
      pool.resize(static_cast<std::size_t>(motion.points));
      for (int i = 0; i < motion.points; ++i) pool[static_cast<std::size_t>(i)] = i;
    }
    rows.resize(points.size());
    for (std::size_t i = 0; i < points.size(); ++i) {
      Eq7Rows& e = rows[i];
      eq7_rows(points[i], K(0, 0), K(1, 1), K(0, 2), K(1, 2), config.vo_discrete, e.a0, e.a1, e.b0, e.b1);
    }
    std::uniform_int_distribution<int> pick(0, static_cast<int>(pool.size()) - 1);
    std::optional<cv::Vec6d> best;
    int best_count = 0;
    for (int it = 0; it < config.vo_iterations; ++it) {
      sample.clear();
      while (sample.size() < 3) {
        const int i = pool[static_cast<std::size_t>(pick(rng))];
        if (std::find(sample.begin(), sample.end(), i) == sample.end()) sample.push_back(i);
      }
      const auto m = solve_eq7(points, K, config.vo_discrete, &sample);
      if (!m) continue;
      const int count = count_inliers(*m, inlier_index);
      if (count > best_count) best_count = count, best = m;
    }
    if (!best) {
      motion.message = "no non-degenerate sample of 3 points";
      return motion;
    }
    // Least squares on the inliers (Min & Huang Eq. 13), twice, re-selecting the inliers.
    cv::Vec6d m = *best;
    for (int pass = 0; pass < 2; ++pass) {
      count_inliers(m, inlier_index);
      if (static_cast<int>(inlier_index.size()) < config.vo_min_points) break;
      const auto refit = solve_eq7(points, K, config.vo_discrete, &inlier_index);
      if (!refit) break;
      m = *refit;
    }
    count_inliers(m, inlier_index);
    if (static_cast<int>(inlier_index.size()) < config.vo_min_points) {
      motion.message = fmt::format("{} inliers of {} points, need {}", inlier_index.size(), motion.points, config.vo_min_points);
      return motion;
    }
    cv::Vec3d t(m[0], m[1], m[2]), r(m[3], m[4], m[5]);
    if (config.vo_refine) {
      // Exact rigid motion on the inliers: object points X_cur, their images in prev.
      object.clear();
      image.clear();
      for (int i : inlier_index) {
        const FlowPoint& p = points[static_cast<std::size_t>(i)];
        const cv::Vec3d ray((p.cur.x - K(0, 2)) / K(0, 0), (p.cur.y - K(1, 2)) / K(1, 1), 1.0);
        const cv::Vec3d X = ray * p.depth;
        object.emplace_back(X[0], X[1], X[2]);
        image.push_back(p.prev);
      }
      cv::Mat rvec(r), tvec(t);
      cv::solvePnPRefineLM(object, image, cv::Mat(K), cv::noArray(), rvec, tvec);
      r = cv::Vec3d(rvec), t = cv::Vec3d(tvec);
      // Inliers again, under the exact model.
      inlier_index.clear();
      const cv::Matx33d R = rotation_from_vector(r);
      for (int i = 0; i < motion.points; ++i) {
        if (rigid_residual(points[static_cast<std::size_t>(i)], R, t, K) < config.vo_threshold) inlier_index.push_back(i);
      }
    }
    motion.R_prev_cur = rotation_from_vector(r);
    motion.t_prev_cur = t;
    motion.V = t;
    motion.W = r;
    double ss = 0.0;
    for (int i : inlier_index) {
      const double e = rigid_residual(points[static_cast<std::size_t>(i)], motion.R_prev_cur, t, K);
      ss += e * e;
      inlier_mask[static_cast<std::size_t>(i)] = 1;
    }
    motion.inliers = static_cast<int>(inlier_index.size());
    motion.rms = motion.inliers > 0 ? std::sqrt(ss / motion.inliers) : 0.0;
    motion.ok = motion.inliers >= config.vo_min_points &&
                motion.inliers >= config.vo_min_inlier_share * motion.points;
    if (!motion.ok) {
      motion.message = fmt::format("{} inliers of {} points after refinement, need {} and a share of {}", motion.inliers,
                                   motion.points, config.vo_min_points, config.vo_min_inlier_share);
    }
    if (!motion.ok) {
      const auto message = motion.message;
      const int corners_found = motion.corners, pts = motion.points, inl = motion.inliers;
      motion = StereoMotion{};
      motion.message = message, motion.corners = corners_found, motion.points = pts, motion.inliers = inl;
    }
    return motion;
  }
};

StereoOdometry::StereoOdometry(const StereoConfig& config, const StereoCalib& calib)
    : impl_(std::make_unique<Impl>(config, calib)) {}
StereoOdometry::~StereoOdometry() = default;
StereoOdometry::StereoOdometry(StereoOdometry&&) noexcept = default;
StereoOdometry& StereoOdometry::operator=(StereoOdometry&&) noexcept = default;
const StereoMotion& StereoOdometry::estimate(const cv::Mat& cur_gray, const cv::Mat& disparity_cur,
                                             const cv::Mat& flow_cur_prev) {
  return impl_->estimate(cur_gray, disparity_cur, flow_cur_prev);
}
const StereoMotion& StereoOdometry::estimate_tracked(const cv::Mat& cur_gray, const cv::Mat& disparity_cur,
                                                     const cv::Mat& prev_gray) {
  return impl_->estimate_tracked(cur_gray, disparity_cur, prev_gray);
}
const std::vector<FlowPoint>& StereoOdometry::points() const { return impl_->points; }
const std::vector<std::uint8_t>& StereoOdometry::inliers() const { return impl_->inlier_mask; }

}  // namespace egotrack
