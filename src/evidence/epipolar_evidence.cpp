#include "egotrack/evidence/epipolar_evidence.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <string>

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include "egotrack/core/camera.hpp"
#include "egotrack/core/error.hpp"
#include "egotrack/evidence/dense_flow.hpp"

namespace egotrack {
namespace {

/// Distance of p from the segment [a, b].
inline double segment_distance(double px, double py, double ax, double ay, double bx, double by) {
  const double ux = bx - ax, uy = by - ay, l2 = ux * ux + uy * uy;
  double s = l2 > 1e-12 ? ((px - ax) * ux + (py - ay) * uy) / l2 : 0.0;
  s = std::clamp(s, 0.0, 1.0);
  const double ex = px - (ax + s * ux), ey = py - (ay + s * uy);
  return std::sqrt(ex * ex + ey * ey);  // (std::hypot's overflow care costs, and nothing here is near it)
}

/// How a static point's match is predicted for this pair.
enum class Mode { Segment, Line, Warp };

/// Depths (cur camera) of the match prev -> cur under X_cur = R X_prev + t, by least squares
/// on Z p = Z' R q + t; nullopt behind either camera or where the rays are too close to
/// parallel to measure depth (near the epipole).
std::optional<cv::Vec3d> triangulate(const cv::Matx33d& K_inv, const cv::Matx33d& R, const cv::Vec3d& t,
                                     cv::Point2f prev, cv::Point2f cur) {
  const cv::Vec3d p = K_inv * cv::Vec3d(cur.x, cur.y, 1.0);
  const cv::Vec3d q = R * (K_inv * cv::Vec3d(prev.x, prev.y, 1.0));
  const double pp = p.dot(p), qq = q.dot(q), pq = p.dot(q);
  const double det = pp * qq - pq * pq;
  // sin^2 of the rays' angle below (1 mrad)^2: the depth is not measurable.
  if (det <= 1e-6 * pp * qq) return std::nullopt;
  const double pt = p.dot(t), qt = q.dot(t);
  const double z = (qq * pt - pq * qt) / det, z_prev = (pq * pt - pp * qt) / det;
  if (z <= 0 || z_prev <= 0) return std::nullopt;
  return p * z;
}

}  // namespace

cv::Matx33d GroundPlane::homography(const cv::Matx33d& K, const cv::Matx33d& R, const cv::Vec3d& t) const {
  // In prev's coordinates the plane is (R^T n) . X = d - n . t.
  const cv::Vec3d n_prev = R.t() * n;
  const double d_prev = d - n.dot(t);
  if (std::abs(d_prev) <= 1e-12) return K * R * K.inv();
  return K * (R + t * n_prev.t() * (1.0 / d_prev)) * K.inv();
}

std::optional<double> GroundPlane::depth_at(const cv::Matx33d& K_inv, double x, double y) const {
  const cv::Vec3d p = K_inv * cv::Vec3d(x, y, 1.0);
  const double s = n.dot(p);
  if (s <= 1e-9) return std::nullopt;
  return d / s;
}

std::optional<GroundPlane> fit_ground_plane(std::span<const cv::Point2f> prev, std::span<const cv::Point2f> cur,
                                            std::span<const std::uint8_t> foreground, const cv::Matx33d& K,
                                            const cv::Matx33d& R, const cv::Vec3d& t, double tolerance,
                                            int min_inliers) {
  const std::size_t n = std::min({prev.size(), cur.size(), foreground.size()});
  const cv::Matx33d K_inv = K.inv();
  std::vector<std::size_t> below;  // background matches below the principal point
  std::vector<cv::Vec3d> pts;      // those of them whose depth is measurable, triangulated
  for (std::size_t i = 0; i < n; ++i) {
    if (foreground[i] || cur[i].y <= K(1, 2)) continue;
    below.push_back(i);
    if (const auto X = triangulate(K_inv, R, t, prev[i], cur[i])) pts.push_back(*X);
  }
  if (static_cast<int>(below.size()) < std::max(3, min_inliers) || pts.size() < 3) return std::nullopt;
  const double cos_max = std::cos(25.0 * CV_PI / 180.0);
  // Matches on the plane are where its homography (prev -> cur) takes them: scored in pixels,
  // where the match noise is (the triangulated depths are poor near the epipole).
  // MSAC: each match costs its squared residual, capped at tolerance^2, so among the planes
  // that take many matches the one that takes them most exactly wins (with small parallax
  // many planes pass a plain count).
  struct Score {
    int inliers = 0;
    double cost = 0.0;
  };
  auto score = [&](const cv::Vec3d& nv, double d) {
    Score sc{0, static_cast<double>(below.size()) * tolerance * tolerance};
    if (d - nv.dot(t) <= 1e-9) return sc;  // the camera would cross the plane
    GroundPlane plane;
    plane.n = nv, plane.d = d;
    const cv::Matx33d H = plane.homography(K, R, t);
    sc.cost = 0.0;
    for (const std::size_t i : below) {
      const cv::Vec3d q = H * cv::Vec3d(prev[i].x, prev[i].y, 1.0);
      const double r2 = q[2] > 1e-12 ? std::pow(q[0] / q[2] - cur[i].x, 2) + std::pow(q[1] / q[2] - cur[i].y, 2)
                                     : tolerance * tolerance;
      sc.inliers += r2 <= tolerance * tolerance ? 1 : 0;
      sc.cost += std::min(r2, tolerance * tolerance);
    }
    return sc;
  };
  cv::RNG rng(0x67726e64);  // fixed: the same frames give the same plane
  GroundPlane best;
  best.inliers = 0;
  double best_cost = std::numeric_limits<double>::infinity();
  const int m = static_cast<int>(pts.size());
  for (int it = 0; it < 300; ++it) {
    const int a = rng.uniform(0, m), b = rng.uniform(0, m), c = rng.uniform(0, m);
    if (a == b || b == c || a == c) continue;
    cv::Vec3d nv = (pts[b] - pts[a]).cross(pts[c] - pts[a]);
    const double len = cv::norm(nv);
    if (len < 1e-12) continue;
    nv *= 1.0 / len;
    if (nv[1] < 0) nv = -nv;  // y down: the ground's normal points down
    if (nv[1] < cos_max) continue;
    const double d = nv.dot(pts[a]);
    if (d <= 0) continue;
    const Score sc = score(nv, d);
    if (sc.cost < best_cost) best.n = nv, best.d = d, best.inliers = sc.inliers, best_cost = sc.cost;
  }
  if (best.inliers < min_inliers) return std::nullopt;
  return best;
}

struct EpipolarEvidence::Impl {
  EpipolarEvidenceConfig config;
  DenseFlow flow;
  MotionEvidence evidence;
  cv::Mat gradient, gradient_scratch;  // weakest-direction gradient of cur (texture_noise)
  cv::Mat reliable;                    // CV_8U: valid and forward-backward consistent
  cv::Mat support_depth;               // CV_32F: depth of the nearest visible ground below
  // The three-frame test: the last pair's flow (t-1 -> t-2), its reliable mask, t-1's
  // weakest gradient and the last pair's motion, kept from the last call.
  struct LastPair {
    cv::Mat flow, reliable, gradient;
    cv::Matx33d K = cv::Matx33d::eye(), R = cv::Matx33d::eye();
    cv::Vec3d t{0, 0, 0};
    bool segment = false;
    int frame = -1;
  } last;
  std::vector<float> ratios;  // the background's depth ratios (scale between the pairs)
  // The longer baseline: the last baseline_frames + 1 frames, newest first, each with the
  // consecutive pair that ended at it: its dense flow back to the frame before and that flow's
  // reliable mask (copied into buffers that the ring's rotation moves, never reallocates), and
  // what the estimator measured of it.
  struct Slot {
    cv::Mat flow, reliable;
    int index = -1;
    double shift = -1.0;  // the pair's median background displacement, pixels; < 0: unknown
    bool usable = false;  // the pair had a calibrated, translating geometry
    bool metric = false;
    cv::Matx33d R = cv::Matx33d::eye();
    cv::Vec3d t{0, 0, 0};
  };
  std::vector<Slot> ring;
  int ring_count = 0;
  // The flow from t back to t-k, chained through the consecutive flows, where every step was
  // reliable; valid where it lands inside t-k.
  struct Chain {
    cv::Mat flow, reliable, valid;
  } chain;
  // The geometry of (t-k, t), fitted to the chained flow (pair_motion).
  struct Pair {
    EpipolarGeometry geometry;
    std::vector<cv::Point2f> points_prev;
    std::vector<std::uint8_t> foreground;
    std::vector<double> residuals;
    cv::Mat inliers;
  } pair;

  explicit Impl(const EpipolarEvidenceConfig& c)
      : config((validate(c), c)), flow(config.flow, -1, config.flow_stride),
        ring(config.baseline_frames > 1 ? static_cast<std::size_t>(config.baseline_frames) + 1 : 0) {}

  /// Dense flow cur -> from and back; ev.valid (the match inside `from`, margin) and
  /// `reliable` (forward-backward consistent too).
  void match(const cv::Mat& cur, const cv::Mat& from) {
    flow.compute(cur, from, true);
    const cv::Mat& flow_back = flow.forward();
    const cv::Mat& flow_fwd = flow.backward();
    const cv::Size size = cur.size();
    evidence.valid.create(size, CV_8U);
    reliable.create(size, CV_8U);
    const int m = config.margin;
    const float lo_x = static_cast<float>(m), lo_y = static_cast<float>(m);
    const float hi_x = static_cast<float>(size.width - 1 - m), hi_y = static_cast<float>(size.height - 1 - m);
    const float fb2 = static_cast<float>(config.fb_tolerance * config.fb_tolerance);
    for (int y = 0; y < size.height; ++y) {
      const cv::Vec2f* fb = flow_back.ptr<cv::Vec2f>(y);
      uchar* v = evidence.valid.ptr<uchar>(y);
      uchar* r = reliable.ptr<uchar>(y);
      const bool row_in = y >= m && y <= size.height - 1 - m;
      for (int x = 0; x < size.width; ++x) {
        const float px = static_cast<float>(x) + fb[x][0], py = static_cast<float>(y) + fb[x][1];
        v[x] = r[x] = 0;
        if (!row_in || x < m || x > size.width - 1 - m || !(px >= lo_x && px <= hi_x && py >= lo_y && py <= hi_y)) continue;
        v[x] = 255;
        // from's pixel (nearest) must flow back to about here.
        const cv::Vec2f ff = flow_fwd.at<cv::Vec2f>(cvRound(py), cvRound(px));
        const float ex = px + ff[0] - static_cast<float>(x), ey = py + ff[1] - static_cast<float>(y);
        r[x] = ex * ex + ey * ey <= fb2 ? 255 : 0;
      }
    }
  }

  /// Keeps cur (and prev, when the ring does not end at it) in the ring with the pair's
  /// background displacement and motion (its flow: keep_flow). Nothing without the longer
  /// baseline.
  void remember(const Frame& prev, const Frame& cur, const EgoMotion& ego) {
    if (ring.empty()) return;
    auto push = [&](const Frame& f) {
      std::rotate(ring.begin(), ring.end() - 1, ring.end());
      Slot& s = ring.front();
      s.index = f.index;
      s.shift = -1.0;
      s.usable = s.metric = false;
      ring_count = std::min(ring_count + 1, static_cast<int>(ring.size()));
    };
    if (ring_count == 0 || ring.front().index != prev.index || ring.front().flow.size() != prev.size()) {
      ring_count = 0;
      push(prev);
    }
    push(cur);
    Slot& s = ring.front();
    const EpipolarGeometry& g = ego.epipolar;
    const std::size_t n = std::min({ego.points_prev.size(), g.points_cur.size(), ego.foreground.size()});
    pair.residuals.clear();
    for (std::size_t i = 0; i < n; ++i) {
      if (ego.foreground[i]) continue;
      const cv::Point2f d = g.points_cur[i] - ego.points_prev[i];
      pair.residuals.push_back(std::sqrt(static_cast<double>(d.x) * d.x + static_cast<double>(d.y) * d.y));
    }
    if (ego.ok && !pair.residuals.empty()) {
      const auto mid = pair.residuals.begin() + static_cast<std::ptrdiff_t>(pair.residuals.size() / 2);
      std::nth_element(pair.residuals.begin(), mid, pair.residuals.end());
      s.shift = *mid;
    }
    s.usable = ego.ok && g.ok && g.calibrated && !g.pure_rotation;
    s.metric = s.usable && g.metric;
    s.R = g.R_cur_prev, s.t = g.t_cur_prev;
  }

  /// The consecutive pair's flow and reliable mask (match), kept in cur's slot.
  void keep_flow() {
    if (ring.empty()) return;
    flow.forward().copyTo(ring.front().flow);
    reliable.copyTo(ring.front().reliable);
  }

  /// chain: the flow from t back to t-k, x + f_0(x) + f_1(x_1) + ..., each step read from the
  /// consecutive flow at the nearest pixel (bilinear reading would mix a walker's flow with
  /// the background's at its edges); reliable where every step was, valid where the chain
  /// stays inside the frames (margin). Chaining follows a small object step by step, where DIS
  /// over the k-frame pair itself lets the background's coarse-level flow swallow its motion
  /// (docs/parallax.md, "Longer temporal baseline").
  void chain_flows(int k, cv::Size size) {
    chain.flow.create(size, CV_32FC2);
    chain.reliable.create(size, CV_8U);
    chain.valid.create(size, CV_8U);
    const int m = config.margin;
    const float lo = static_cast<float>(m), hi_x = static_cast<float>(size.width - 1 - m),
                hi_y = static_cast<float>(size.height - 1 - m);
    for (int y = 0; y < size.height; ++y) {
      cv::Vec2f* out = chain.flow.ptr<cv::Vec2f>(y);
      uchar* r = chain.reliable.ptr<uchar>(y);
      uchar* v = chain.valid.ptr<uchar>(y);
      for (int x = 0; x < size.width; ++x) {
        float px = static_cast<float>(x), py = static_cast<float>(y);
        bool ok = true, inside = true;
        for (int j = 0; j < k && inside; ++j) {
          const Slot& s = ring[static_cast<std::size_t>(j)];
          const int ix = cvRound(px), iy = cvRound(py);
          if (ix < 0 || iy < 0 || ix >= size.width || iy >= size.height) {
            inside = false;
            break;
          }
          ok = ok && s.reliable.at<uchar>(iy, ix) != 0;
          const cv::Vec2f f = s.flow.at<cv::Vec2f>(iy, ix);
          px += f[0], py += f[1];
        }
        inside = inside && y >= m && y <= size.height - 1 - m && x >= m && x <= size.width - 1 - m &&
                 px >= lo && px <= hi_x && py >= lo && py <= hi_y;
        out[x] = cv::Vec2f(px - static_cast<float>(x), py - static_cast<float>(y));
        v[x] = inside ? 255 : 0;
        r[x] = inside && ok ? 255 : 0;
      }
    }
  }

  /// k: the most frames back, up to baseline_frames, over which the background's displacement
  /// (the pairs' median displacements, summed) stays within baseline_max_shift and every pair
  /// had an ego-motion; 1 unless this pair has a calibrated, translating geometry.
  [[nodiscard]] int baseline() const {
    if (ring.empty() || !ring.front().usable) return 1;
    int k = 1;
    double total = 0.0;
    for (int j = 1; j <= config.baseline_frames && j < ring_count; ++j) {
      const Slot& s = ring[static_cast<std::size_t>(j - 1)];  // the pair (t-j, t-j+1)
      if (s.shift < 0.0) break;
      total += s.shift;
      if (total > config.baseline_max_shift) break;
      k = j;
    }
    return k;
  }

  /// The geometry of (t-k, t) from the chained flow (reliable pixels on a grid): the essential
  /// matrix by RANSAC (at the chain's noise, sqrt(k) x flow_noise) and the pose it implies.
  /// Without an IMU the pairs' translations have unit length each and unknown relative scale,
  /// so they do not compose; the pair's own correspondences give its geometry directly. With an IMU on
  /// every pair, t takes the length of the composed metric translation. False (use k = 1)
  /// with too few correspondences or inliers, or where the rotation alone explains the pair.
  bool pair_motion(const EgoMotion& ego, int k) {
    const EpipolarGeometry& g1 = ego.epipolar;
    EpipolarGeometry& g = pair.geometry;
    const cv::Mat& f = chain.flow;
    const cv::Size size = f.size();
    // About 1200 samples whatever the frame size: plenty for RANSAC, cheap to score.
    const int step = std::max(4, static_cast<int>(std::sqrt(size.area() / 1200.0)));
    g.points_cur.clear();
    pair.points_prev.clear();
    for (int y = step / 2; y < size.height; y += step) {
      const cv::Vec2f* fb = f.ptr<cv::Vec2f>(y);
      const uchar* r = chain.reliable.ptr<uchar>(y);
      for (int x = step / 2; x < size.width; x += step) {
        if (!r[x]) continue;
        g.points_cur.emplace_back(static_cast<float>(x), static_cast<float>(y));
        pair.points_prev.emplace_back(static_cast<float>(x) + fb[x][0], static_cast<float>(y) + fb[x][1]);
      }
    }
    constexpr int kMinInliers = 30;
    if (static_cast<int>(g.points_cur.size()) < kMinInliers) return false;
    const cv::Mat K(g1.K);
    // RANSAC draws from OpenCV's thread-local generator: seeded here (and restored) so that the
    // same frames give the same pair geometry whatever ran before.
    cv::RNG& rng = cv::theRNG();
    const std::uint64_t saved = rng.state;
    rng.state = 0x6b2d70616972;
    const cv::Mat E =
        cv::findEssentialMat(pair.points_prev, g.points_cur, K, cv::RANSAC, 0.999,
                             config.flow_noise * std::sqrt(static_cast<double>(k)), pair.inliers);
    rng.state = saved;
    if (E.rows != 3 || E.cols != 3) return false;  // none, or several solutions stacked
    cv::Mat R, t;
    // The far street is hundreds of camera steps away: recoverPose's default 50 units would
    // count it as behind the camera.
    constexpr double kFar = 1e6;
    const int good = cv::recoverPose(E, pair.points_prev, g.points_cur, K, R, t, kFar, pair.inliers);
    if (good < kMinInliers) return false;
    R.convertTo(cv::Mat(3, 3, CV_64F, g.R_cur_prev.val), CV_64F);
    t.convertTo(cv::Mat(3, 1, CV_64F, g.t_cur_prev.val), CV_64F);
    // recoverPose leaves its cheirality inliers in the mask: the rest is foreground.
    const uchar* in = pair.inliers.ptr<uchar>();
    pair.foreground.assign(g.points_cur.size(), 0);
    pair.residuals.clear();
    const cv::Matx33d H_inf = g1.K * g.R_cur_prev * g1.K.inv();
    for (std::size_t i = 0; i < g.points_cur.size(); ++i) {
      pair.foreground[i] = in[i] ? 0 : 1;
      if (!in[i]) continue;
      const cv::Vec3d q = H_inf * cv::Vec3d(pair.points_prev[i].x, pair.points_prev[i].y, 1.0);
      if (q[2] <= 1e-12) continue;
      const double ex = q[0] / q[2] - g.points_cur[i].x, ey = q[1] / q[2] - g.points_cur[i].y;
      pair.residuals.push_back(std::sqrt(ex * ex + ey * ey));
    }
    // As the estimator decides it (epipolar.cpp, kRotationResidual): the rotation-only
    // homography explaining the background within 0.3 px leaves no translation to measure.
    constexpr double kRotationResidual = 0.3;
    if (pair.residuals.empty()) return false;
    const auto mid = pair.residuals.begin() + static_cast<std::ptrdiff_t>(pair.residuals.size() / 2);
    std::nth_element(pair.residuals.begin(), mid, pair.residuals.end());
    if (*mid < kRotationResidual) return false;
    bool metric = true;
    cv::Vec3d t_metric(0, 0, 0);  // X_t = R X_{t-k} + t composed over the pairs, oldest first
    for (int j = k; j >= 1; --j) {
      const Slot& s = ring[static_cast<std::size_t>(j - 1)];
      metric = metric && s.metric;
      t_metric = s.R * t_metric + s.t;
    }
    g.metric = metric;
    if (metric) g.t_cur_prev *= cv::norm(t_metric);
    g.F_cur_prev = fundamental_from_motion(g1.K, RelativeMotion{g.R_cur_prev, g.t_cur_prev});
    g.K = g1.K;
    g.ok = g.calibrated = true;
    g.pure_rotation = false;
    g.source = "essential (dense flow over the pair)";
    return true;
  }

  const MotionEvidence& compute(const Frame& prev, const Frame& cur, const EgoMotion& ego) {
    if (prev.empty() || cur.empty()) throw InputError("epipolar evidence: empty frame");
    if (prev.size() != cur.size()) {
      throw InputError("epipolar evidence: frame " + std::to_string(cur.index) + " (" + cur.source +
                       ") differs in size from the previous frame");
    }
    const cv::Size size = cur.size();
    auto& ev = evidence;
    ev.frame = cur.index;
    ev.trusted = ego.ok;
    // The pair: (t-k, t) when the longer baseline applies (baseline_frames > 1), else (t-1, t).
    remember(prev, cur, ego);
    // Flow from cur back to prev gives each pixel of cur (where the evidence lives) its match
    // in prev; the flow from prev to cur checks it.
    match(cur.gray, prev.gray);
    keep_flow();
    int k = baseline();
    if (k > 1) {
      chain_flows(k, size);
      if (!pair_motion(ego, k)) k = 1;  // the k-frame pair's geometry did not hold: consecutive frames
    }
    if (k > 1) chain.valid.copyTo(ev.valid);
    const cv::Mat& flow_back = k > 1 ? chain.flow : flow.forward();  // cur -> t-k, CV_32FC2
    const cv::Mat& rel = k > 1 ? chain.reliable : reliable;
    const bool textured = config.texture_noise > 0.0;
    // The flow's patches live in cur (the flow runs from cur back to prev).
    if (textured) weakest_gradient(cur.gray, config.texture_window, gradient, gradient_scratch);

    const EpipolarGeometry& g = k > 1 ? pair.geometry : ego.epipolar;
    const std::vector<cv::Point2f>& points_prev = k > 1 ? pair.points_prev : ego.points_prev;
    const std::vector<std::uint8_t>& foreground = k > 1 ? pair.foreground : ego.foreground;
    Mode mode = Mode::Warp;
    if (ego.ok && g.ok && !g.pure_rotation) mode = g.calibrated ? Mode::Segment : Mode::Line;
    ev.model = mode == Mode::Segment ? "epipolar"
               : mode == Mode::Line  ? "epipolar (fundamental matrix: line distance only)"
               : ego.ok              ? "epipolar: rotation-only fallback (2-D warp residual)"
                                     : "epipolar: no ego-motion (flow magnitude, untrusted)";
    // R, t and K only mean something in Segment mode (with F alone K is not known).
    const bool segment = mode == Mode::Segment;
    const cv::Matx33d K_inv = segment ? g.K.inv() : cv::Matx33d::eye();
    const cv::Matx33d H_inf = segment ? g.K * g.R_cur_prev * K_inv : cv::Matx33d::eye();
    const cv::Vec3d b = g.K * g.t_cur_prev;
    const double t_norm = cv::norm(g.t_cur_prev);
    // Without a metric translation the nearest depth is in camera steps: t spans k of them.
    const double z_min =
        g.metric ? config.min_depth : config.min_depth_steps * (t_norm > 0 ? t_norm : 1.0) / static_cast<double>(k);
    const cv::Matx33d& F = g.F_cur_prev;
    const cv::Matx33d H = ego.ok ? ego.warp.H_cur_prev : cv::Matx33d::eye();
    std::optional<GroundPlane> ground;
    if (segment && config.ground_bound) {
      ground = fit_ground_plane(points_prev, g.points_cur, foreground, g.K, g.R_cur_prev, g.t_cur_prev);
      if (ground) ev.model = "epipolar (ground bound)";
    }
    if (k > 1) ev.model += " over " + std::to_string(k) + " frames";
    // The ground's depth along pixel (x, y)'s ray, d / (n . K^-1 (x, y, 1)) (GroundPlane::depth_at),
    // with n . K^-1 folded into one row once per frame: both loops below need it per pixel.
    cv::Vec3d ground_row(0, 0, 0);
    if (ground) ground_row = K_inv.t() * ground->n;
    auto ground_depth = [&](int x, int y) -> double {  // 0: at or above the horizon
      const double sdot = ground_row[0] * x + ground_row[1] * y + ground_row[2];
      return sdot > 1e-9 ? ground->d / sdot : 0.0;
    };

    ev.diff.create(size, CV_32F);
    const int m = config.margin;
    // A chain of k consecutive flows errs as k independent flows do: sqrt(k) times one.
    const double chain_noise = std::sqrt(static_cast<double>(k));
    const double noise = config.flow_noise * chain_noise, inv_sat = 1.0 / config.saturation,
                 relative = config.relative_noise;
    auto noise_at = [&](int y, int x) {
      // 1e-3 grey levels per pixel: a flat patch's noise is huge but finite.
      return textured ? noise + chain_noise * config.texture_noise /
                                    std::max(1e-3, static_cast<double>(gradient.at<float>(y, x)))
                      : noise;
    };
    // With the ground: the depth of the nearest visible ground below each pixel (its column),
    // 0 where there is none. A static thing stands on the ground (or on something that does),
    // so it is no nearer than the first ground seen below it (the stixel world's assumption).
    const bool support = ground.has_value() && config.support_bound;
    if (support) {
      const cv::Matx33d Hg = ground->homography(g.K, g.R_cur_prev, g.t_cur_prev);
      support_depth.create(size, CV_32F);
      std::vector<float> carry(static_cast<std::size_t>(size.width), 0.0f);
      for (int y = size.height - 1; y >= 0; --y) {
        const cv::Vec2f* fb = flow_back.ptr<cv::Vec2f>(y);
        const uchar* r = rel.ptr<uchar>(y);
        float* sd = support_depth.ptr<float>(y);
        for (int x = 0; x < size.width; ++x) {
          sd[x] = carry[static_cast<std::size_t>(x)];
          if (!r[x]) continue;
          const double zg = ground_depth(x, y);
          if (zg <= 0) continue;
          const double px = x + fb[x][0], py = y + fb[x][1];
          const cv::Vec3d q = Hg * cv::Vec3d(px, py, 1.0), a = H_inf * cv::Vec3d(px, py, 1.0);
          if (q[2] <= 1e-12 || a[2] <= 1e-12) continue;
          // Ground where the pixel moves as the ground does, and the ground's own parallax
          // there is large enough to tell it from a farther surface.
          const double qx = q[0] / q[2], qy = q[1] / q[2];
          const double gx = qx - a[0] / a[2], gy = qy - a[1] / a[2], ex = qx - x, ey = qy - y;
          const double parallax = std::sqrt(gx * gx + gy * gy);
          const double tol = noise_at(y, x) + relative * parallax;
          if (parallax > 2.0 * tol && ex * ex + ey * ey <= tol * tol) carry[static_cast<std::size_t>(x)] = static_cast<float>(zg);
        }
      }
    }
    // Three frames (t-2, t-1, t): the last pair must be the one just before, calibrated too.
    const bool three = segment && k == 1 && config.three_frame && last.segment && last.frame == prev.index &&
                       last.flow.size() == size && last.K == g.K;
    const cv::Matx33d H_inf1 = three ? g.K * last.R * K_inv : cv::Matx33d::eye();
    // Where pixel x of t came from over both pairs: x' in t-1 (this pair's flow) and x'' in
    // t-2 (the last pair's, at x''s nearest pixel). False where either is unreliable.
    auto track_back = [&](float px, float py, cv::Point2f& pp) {
      const int ix = cvRound(px), iy = cvRound(py);
      if (ix < 0 || iy < 0 || ix >= size.width || iy >= size.height || !last.reliable.at<uchar>(iy, ix)) return false;
      const cv::Vec2f f = last.flow.at<cv::Vec2f>(iy, ix);
      pp = cv::Point2f(px + f[0], py + f[1]);
      return true;
    };
    auto last_noise = [&](float px, float py) {
      const int ix = std::clamp(cvRound(px), 0, size.width - 1), iy = std::clamp(cvRound(py), 0, size.height - 1);
      return textured && !last.gradient.empty()
                 ? noise + config.texture_noise / std::max(1e-3, static_cast<double>(last.gradient.at<float>(iy, ix)))
                 : noise;
    };
    // Parallax of the last pair at x' (distance from the infinite-depth image of x''), and
    // whether it is large enough for a depth (twice its noise, as for the support bound).
    auto last_parallax = [&](float px, float py, const cv::Point2f& pp, double& p1, double& n1) {
      const cv::Vec3d a1 = H_inf1 * cv::Vec3d(pp.x, pp.y, 1.0);
      if (a1[2] <= 1e-9) return false;
      const double gx = px - a1[0] / a1[2], gy = py - a1[1] / a1[2];
      p1 = std::sqrt(gx * gx + gy * gy);
      n1 = last_noise(px, py);
      return p1 > 2.0 * (n1 + relative * p1);
    };
    // The pairs' translations have their own units (unit length without an IMU): the depth at
    // t-1 from this pair over that from the last one, median over measurable pixels (the
    // static background is most of them), rescales the last pair's depths.
    double scale = 0.0;
    if (three) {
      ratios.clear();
      const cv::Matx33d R2t = g.R_cur_prev.t();
      constexpr int kStep = 4;
      for (int y = m; y < size.height - m; y += kStep) {
        const cv::Vec2f* fb = flow_back.ptr<cv::Vec2f>(y);
        const uchar* r = rel.ptr<uchar>(y);
        for (int x = m; x < size.width - m; x += kStep) {
          if (!r[x]) continue;
          const float px = static_cast<float>(x) + fb[x][0], py = static_cast<float>(y) + fb[x][1];
          cv::Point2f pp;
          double p1 = 0, n1 = 0;
          if (!track_back(px, py, pp) || !last_parallax(px, py, pp, p1, n1)) continue;
          const cv::Vec3d a = H_inf * cv::Vec3d(px, py, 1.0);
          if (a[2] <= 1e-9) continue;
          const double gx = x - a[0] / a[2], gy = y - a[1] / a[2], p2 = std::sqrt(gx * gx + gy * gy);
          if (!(p2 > 2.0 * (noise_at(y, x) + relative * p2))) continue;
          const auto X1 = triangulate(K_inv, last.R, last.t, pp, cv::Point2f(px, py));  // in t-1
          const auto X2 = triangulate(K_inv, g.R_cur_prev, g.t_cur_prev, cv::Point2f(px, py),
                                      cv::Point2f(static_cast<float>(x), static_cast<float>(y)));  // in t
          if (!X1 || !X2) continue;
          const double z2 = (R2t * (*X2 - g.t_cur_prev))[2];  // this pair's depth at t-1
          if (z2 > 0) ratios.push_back(static_cast<float>(z2 / (*X1)[2]));
        }
      }
      // Fewer than this many measurable pixels: no scale, no three-frame test on this frame.
      constexpr std::size_t kMinRatios = 30;
      if (ratios.size() >= kMinRatios) {
        const auto mid = ratios.begin() + static_cast<std::ptrdiff_t>(ratios.size() / 2);
        std::nth_element(ratios.begin(), mid, ratios.end());
        scale = *mid;
      }
      if (scale > 0) ev.model += " + three-frame";
    }
    for (int y = 0; y < size.height; ++y) {
      const cv::Vec2f* fb = flow_back.ptr<cv::Vec2f>(y);
      const uchar* r = rel.ptr<uchar>(y);
      float* d = ev.diff.ptr<float>(y);
      for (int x = 0; x < size.width; ++x) {
        d[x] = 0.0f;
        if (!r[x]) continue;
        const float px = static_cast<float>(x) + fb[x][0], py = static_cast<float>(y) + fb[x][1];
        double dist = 0.0;
        if (mode == Mode::Segment) {
          const cv::Vec3d a = H_inf * cv::Vec3d(px, py, 1.0);
          if (a[2] <= 1e-9) continue;
          // The nearest plausible depth (prev camera); nearer when the camera would pass it
          // within the step; with the ground, no nearer than the ground it stands on. A depth
          // Z' in prev is Z' a3 + b3 in cur.
          double z = b[2] < 0 ? std::max(z_min, -2.0 * b[2] / a[2]) : z_min;
          if (support) {
            const float zs = support_depth.at<float>(y, x);
            if (zs > 0) z = std::max(z, (zs / (1.0 + config.ground_margin) - b[2]) / a[2]);
          }
          const double w = z * a[2] + b[2];
          const double ix = a[0] / a[2], iy = a[1] / a[2];
          const double nx = (z * a[0] + b[0]) / w, ny = (z * a[1] + b[1]) / w;
          // The far end: infinite depth, or the ground along this pixel's ray, never nearer
          // than the near end.
          double fx = ix, fy = iy;
          if (ground) {
            if (const double zg = ground_depth(x, y); zg > 0) {
              const double z_far = std::max(z, (zg * (1.0 + config.ground_margin) - b[2]) / a[2]);
              const double wf = z_far * a[2] + b[2];
              fx = (z_far * a[0] + b[0]) / wf, fy = (z_far * a[1] + b[1]) / wf;
            }
          }
          const double rx = x - ix, ry = y - iy;
          dist = segment_distance(x, y, fx, fy, nx, ny) - relative * std::sqrt(rx * rx + ry * ry);
        } else if (mode == Mode::Line) {
          const cv::Vec3d l = F * cv::Vec3d(px, py, 1.0);
          const double n = std::sqrt(l[0] * l[0] + l[1] * l[1]);
          dist = n > 0 ? std::abs(l[0] * x + l[1] * y + l[2]) / n : 0.0;
        } else {
          const cv::Vec3d q = H * cv::Vec3d(px, py, 1.0);
          if (std::abs(q[2]) > 1e-12) {
            const double ex = q[0] / q[2] - x, ey = q[1] / q[2] - y;
            dist = std::sqrt(ex * ex + ey * ey);
          } else {
            dist = 0.0;
          }
        }
        const double n2 = noise_at(y, x);
        double e = std::max(0.0, dist - n2);
        cv::Point2f pp;
        double p1 = 0, n1 = 0;
        if (scale > 0 && track_back(px, py, pp) && last_parallax(px, py, pp, p1, n1)) {
          if (const auto X1 = triangulate(K_inv, last.R, last.t, pp, cv::Point2f(px, py))) {
            // The static point at the last pair's depth (rescaled), moved by this pair: where it
            // lands in t. Its error: this pair's flow error (n2 + relative x its parallax), and
            // the last pair's, which moves the predicted parallax by the same share of itself
            // as it moves the last parallax p1; independent, so they add in quadrature.
            const cv::Vec3d a = H_inf * cv::Vec3d(px, py, 1.0);
            const double z = scale * (*X1)[2], w = z * a[2] + b[2];
            if (a[2] > 1e-9 && w > 1e-9) {
              const double qx = (z * a[0] + b[0]) / w, qy = (z * a[1] + b[1]) / w;
              const double ix = a[0] / a[2], iy = a[1] / a[2];
              const double p2 = std::sqrt((x - ix) * (x - ix) + (y - iy) * (y - iy));
              const double p2_predicted = std::sqrt((qx - ix) * (qx - ix) + (qy - iy) * (qy - iy));
              const double s2 = n2 + relative * p2, s1 = (n1 + relative * p1) * p2_predicted / p1;
              const double dist3 = std::sqrt((x - qx) * (x - qx) + (y - qy) * (y - qy));
              e = std::max(e, dist3 - std::sqrt(s1 * s1 + s2 * s2));
            }
          }
        }
        d[x] = static_cast<float>(std::min(1.0, e * inv_sat));
      }
    }
    cv::integral(ev.diff, ev.integral, CV_64F);
    if (config.three_frame) {
      // This pair is the next call's last one.
      flow_back.copyTo(last.flow);
      rel.copyTo(last.reliable);
      if (textured) cv::swap(gradient, last.gradient);
      last.K = g.K, last.R = g.R_cur_prev, last.t = g.t_cur_prev;
      last.segment = segment && k == 1;  // a k-frame pair is not the pair just before the next
      last.frame = cur.index;
    }
    return ev;
  }
};

EpipolarEvidence::EpipolarEvidence(const EpipolarEvidenceConfig& config) : impl_(std::make_unique<Impl>(config)) {}
EpipolarEvidence::~EpipolarEvidence() = default;

void EpipolarEvidence::reset() {
  impl_->last = {};
  impl_->ring_count = 0;
}

const MotionEvidence& EpipolarEvidence::compute(const Frame& prev, const Frame& cur, const EgoMotion& ego) {
  return impl_->compute(prev, cur, ego);
}

}  // namespace egotrack
