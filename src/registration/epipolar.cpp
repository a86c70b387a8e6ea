#include "egotrack/registration/epipolar.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>

#include <fmt/format.h>
#include <opencv2/calib3d.hpp>
#include <opencv2/features2d.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/video/tracking.hpp>

#include "egotrack/core/error.hpp"
#include "egotrack/core/warp.hpp"
#include "egotrack/registration/imu_prior.hpp"

namespace egotrack {

double epipolar_distance(const cv::Matx33d& F, cv::Point2f prev, cv::Point2f cur) {
  const cv::Vec3d l = F * cv::Vec3d(prev.x, prev.y, 1.0);
  const double n = std::hypot(l[0], l[1]);
  if (n <= 0) return std::numeric_limits<double>::infinity();
  return std::abs(l[0] * cur.x + l[1] * cur.y + l[2]) / n;
}

int samples_needed(double confidence, double outlier_share, int sample_size) {
  const double good = std::pow(1.0 - std::clamp(outlier_share, 0.0, 1.0), sample_size);
  if (good >= 1.0) return 1;
  if (good <= 0.0) return std::numeric_limits<int>::max();
  const double n = std::ceil(std::log(1.0 - std::clamp(confidence, 0.0, 1.0 - 1e-12)) / std::log(1.0 - good));
  return n >= static_cast<double>(std::numeric_limits<int>::max()) ? std::numeric_limits<int>::max()
                                                                    : std::max(1, static_cast<int>(n));
}

namespace {

EpipolarSplit failed(EpipolarSplit s, std::string message) {
  s.ok = false;
  s.message = std::move(message);
  return s;
}

/// distance and foreground of every correspondence under F; returns the background count.
int classify(const cv::Matx33d& F, const std::vector<cv::Point2f>& prev, const std::vector<cv::Point2f>& cur,
             double threshold, EpipolarSplit& s) {
  const std::size_t n = prev.size();
  s.distance.resize(n);
  s.foreground.resize(n);
  int background = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const double d = epipolar_distance(F, prev[i], cur[i]);
    s.distance[i] = static_cast<float>(d);
    s.foreground[i] = d > threshold ? 1 : 0;
    background += s.foreground[i] ? 0 : 1;
  }
  return background;
}

void gather(const std::vector<cv::Point2f>& prev, const std::vector<cv::Point2f>& cur,
            const std::vector<std::uint8_t>& foreground, std::vector<cv::Point2f>& bp, std::vector<cv::Point2f>& bc) {
  bp.clear();
  bc.clear();
  for (std::size_t i = 0; i < prev.size(); ++i) {
    if (!foreground[i]) {
      bp.push_back(prev[i]);
      bc.push_back(cur[i]);
    }
  }
}

/// MSAC's score of F: sum over all correspondences of min(d^2, t^2), d the epipolar distance.
double truncated_cost(const cv::Matx33d& F, const std::vector<cv::Point2f>& prev, const std::vector<cv::Point2f>& cur,
                      double t) {
  double sum = 0.0;
  for (std::size_t i = 0; i < prev.size(); ++i) {
    const double d = epipolar_distance(F, prev[i], cur[i]);
    sum += std::min(d * d, t * t);
  }
  return sum;
}

std::optional<cv::Matx33d> to_F(const cv::Mat& m) {
  if (m.rows != 3 || m.cols != 3) return std::nullopt;  // empty, or 9x3 (several 7-point solutions)
  cv::Matx33d F;
  m.convertTo(cv::Mat(3, 3, CV_64F, F.val), CV_64F);
  const double n = cv::norm(F);
  if (!(n > 0) || !std::isfinite(n)) return std::nullopt;
  return F * (1.0 / n);
}

}  // namespace

EpipolarSplit split_by_epipolar(const std::vector<cv::Point2f>& prev, const std::vector<cv::Point2f>& cur,
                                const std::optional<cv::Matx33d>& F_prior, const EpipolarConfig& cfg) {
  EpipolarSplit s;
  if (prev.size() != cur.size()) throw std::invalid_argument("split_by_epipolar: prev and cur differ in size");
  const int n = static_cast<int>(prev.size());
  if (n < cfg.min_background) {
    return failed(s, fmt::format("{} correspondences, need {}", n, cfg.min_background));
  }
  cv::Matx33d F;
  if (F_prior) {
    F = *F_prior;
    s.used_prior = true;
  } else {
    // Without an IMU: F from RANSAC on all correspondences (the "previous method" Jung et al.
    // compare with).
    const auto Fr =
        to_F(cv::findFundamentalMat(prev, cur, cv::FM_RANSAC, cfg.ransac_threshold, cfg.ransac_confidence));
    if (!Fr) return failed(s, "RANSAC found no fundamental matrix");
    F = *Fr;
  }
  std::vector<cv::Point2f> bp, bc;
  cv::Mat refit_inliers;
  // The first split with the IMU prior is wider: the IMU's own error shifts the epipolar
  // lines (more where the flow is large), and a 1 px split would refit on a skewed background.
  int background = classify(F, prev, cur, F_prior ? cfg.prior_threshold : cfg.threshold, s);
  // OpenCV's LMedS draws samples for 45% outliers (450 at 0.999). That is what a split by a
  // noisy sensor's F at prior_threshold can leave; a split by a fit to these matches (RANSAC
  // F or E) at threshold leaves only the movers within it of their lines: sized for
  // refit_outlier_share then (the standard count, samples_needed).
  const bool sensor_start = F_prior && cfg.prior_threshold > cfg.threshold;
  constexpr int kOpenCvOwnCount = 1000;  // findFundamentalMat's default cap: LMedS's own 450 apply
  const int lmeds_samples =
      sensor_start ? kOpenCvOwnCount : samples_needed(cfg.ransac_confidence, cfg.refit_outlier_share, 7);
  for (int it = 0; it < cfg.iterations; ++it) {
    if (background < cfg.min_background) {
      return failed(s, fmt::format("{} background features after split {}, need {}", background, it + 1,
                                   cfg.min_background));
    }
    gather(prev, cur, s.foreground, bp, bc);
    // Normalised eight-point (OpenCV's FM_8POINT normalises the points, Hartley 1997).
    const auto F8 = to_F(cv::findFundamentalMat(bp, bc, cv::FM_8POINT));
    if (!F8) return failed(s, "the eight-point fit failed");
    if (cfg.robust_refit) {
      // The split's background still holds the movers that happen to lie near their epipolar
      // lines (10-20% of it when objects cover half the image, more where they move along
      // them), and a least-squares refit follows them: one bad start, the next split is
      // worse, and so on (3-D turning scene, 50% coverage, noisy IMU: accuracy 0.94 -> 0.84
      // -> 0.77 -> 0.73 over the refits of one pair). Candidates: F so far (the IMU's at
      // first), the plain eight-point fit, and an eight-point fit on the inliers of least
      // median of squares (robust while movers are under half of the split's background);
      // the one with the lowest truncated cost over all correspondences wins (MSAC's score),
      // so a refit never scores worse than the F it started from.
      cv::Matx33d best = F;
      double best_cost = truncated_cost(F, prev, cur, cfg.threshold);
      const double plain_cost = truncated_cost(*F8, prev, cur, cfg.threshold);
      if (plain_cost < best_cost) {
        best = *F8;
        best_cost = plain_cost;
      }
      // refit_ransac: RANSAC at the split's own threshold, stopping as soon as its inlier share
      // makes the rest of the samples unneeded (at most the same count); not after an IMU
      // split, whose background can hold more outliers than RANSAC's stop assumes.
      const bool ransac = cfg.refit_ransac && !sensor_start;
      const auto Fm = to_F(cv::findFundamentalMat(bp, bc, ransac ? cv::FM_RANSAC : cv::FM_LMEDS, cfg.threshold,
                                                  cfg.ransac_confidence, lmeds_samples, refit_inliers));
      if (Fm && cv::countNonZero(refit_inliers) >= 8) {
        std::size_t kept = 0;
        for (int i = 0; i < refit_inliers.rows; ++i) {
          if (!refit_inliers.at<uchar>(i)) continue;
          bp[kept] = bp[static_cast<std::size_t>(i)];
          bc[kept] = bc[static_cast<std::size_t>(i)];
          ++kept;
        }
        bp.resize(kept);
        bc.resize(kept);
        const auto Fr = to_F(cv::findFundamentalMat(bp, bc, cv::FM_8POINT));
        if (Fr && truncated_cost(*Fr, prev, cur, cfg.threshold) < best_cost) best = *Fr;
      }
      F = best;
    } else {
      F = *F8;
    }
    ++s.iterations;
    // With the IMU prior the threshold steps down from prior_threshold to threshold over the
    // iterations: each refit is trusted a little more than the IMU before it.
    const double w = (it + 1.0) / cfg.iterations;
    const double thr = F_prior ? cfg.prior_threshold + (cfg.threshold - cfg.prior_threshold) * w : cfg.threshold;
    background = classify(F, prev, cur, thr, s);
  }
  // RANSAC removes what remains among the background, then one more eight-point fit on its
  // inliers gives the final F, and the final split of every correspondence.
  if (background >= cfg.min_background) {
    gather(prev, cur, s.foreground, bp, bc);
    cv::Mat inliers;
    const auto Fr =
        to_F(cv::findFundamentalMat(bp, bc, cv::FM_RANSAC, cfg.ransac_threshold, cfg.ransac_confidence, inliers));
    if (Fr && cv::countNonZero(inliers) >= cfg.min_background) {
      std::vector<cv::Point2f> ip, ic;
      for (int i = 0; i < inliers.rows; ++i) {
        if (inliers.at<uchar>(i)) {
          ip.push_back(bp[static_cast<std::size_t>(i)]);
          ic.push_back(bc[static_cast<std::size_t>(i)]);
        }
      }
      const auto F8 = to_F(cv::findFundamentalMat(ip, ic, cv::FM_8POINT));
      const cv::Matx33d Ff = F8 ? *F8 : *Fr;
      // With robust_refit the final fit, too, must not score worse than the F before it.
      if (!cfg.robust_refit ||
          truncated_cost(Ff, prev, cur, cfg.threshold) <= truncated_cost(F, prev, cur, cfg.threshold)) {
        F = Ff;
      }
      background = classify(F, prev, cur, cfg.threshold, s);
    }
  }
  s.F_cur_prev = F;
  s.background_count = background;
  if (background < cfg.min_background) {
    return failed(s, fmt::format("{} background features, need {}", background, cfg.min_background));
  }
  s.ok = true;
  return s;
}

namespace {

/// Foreground = transfer error under H above config.static_displacement (H = I: displacement).
EpipolarSplit split_by_transfer(const std::vector<cv::Point2f>& prev, const std::vector<cv::Point2f>& cur,
                                const cv::Matx33d& H, const EpipolarConfig& cfg, EpipolarSplit s, const char* what) {
  const std::size_t n = prev.size();
  s.distance.resize(n);
  s.foreground.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    const cv::Vec3d q = H * cv::Vec3d(prev[i].x, prev[i].y, 1.0);
    const double d = q[2] > 1e-12 ? std::hypot(q[0] / q[2] - cur[i].x, q[1] / q[2] - cur[i].y)
                                  : std::numeric_limits<double>::infinity();
    s.distance[i] = static_cast<float>(d);
    s.foreground[i] = d > cfg.static_displacement ? 1 : 0;
    s.background_count += s.foreground[i] ? 0 : 1;
  }
  if (s.background_count < cfg.min_background) {
    return failed(s, fmt::format("{} {}, need {}", s.background_count, what, cfg.min_background));
  }
  s.ok = true;
  return s;
}

}  // namespace

EpipolarSplit split_by_displacement(const std::vector<cv::Point2f>& prev, const std::vector<cv::Point2f>& cur,
                                    const EpipolarConfig& cfg) {
  if (prev.size() != cur.size()) throw std::invalid_argument("split_by_displacement: prev and cur differ in size");
  EpipolarSplit s;
  s.static_camera = true;
  return split_by_transfer(prev, cur, cv::Matx33d::eye(), cfg, std::move(s), "still features");
}

EpipolarSplit split_by_rotation(const std::vector<cv::Point2f>& prev, const std::vector<cv::Point2f>& cur,
                                const cv::Matx33d& H_cur_prev, const EpipolarConfig& cfg) {
  if (prev.size() != cur.size()) throw std::invalid_argument("split_by_rotation: prev and cur differ in size");
  EpipolarSplit s;
  s.pure_rotation = true;
  return split_by_transfer(prev, cur, H_cur_prev, cfg, std::move(s), "features follow the rotation");
}

namespace {

/// Median transfer error of the background matches under H, pixels.
double median_transfer(const cv::Matx33d& H, const std::vector<cv::Point2f>& bp, const std::vector<cv::Point2f>& bc,
                       std::vector<double>& r) {
  r.resize(bp.size());
  for (std::size_t i = 0; i < bp.size(); ++i) {
    const cv::Vec3d q = H * cv::Vec3d(bp[i].x, bp[i].y, 1.0);
    r[i] = std::abs(q[2]) > 1e-12 ? std::hypot(q[0] / q[2] - bc[i].x, q[1] / q[2] - bc[i].y) : 1e9;
  }
  if (r.empty()) return 0.0;
  std::nth_element(r.begin(), r.begin() + static_cast<std::ptrdiff_t>(r.size() / 2), r.end());
  return r[r.size() / 2];
}

/// The geometry handed on in EgoMotion::epipolar: F of the split, and with K the rotation
/// and translation (from the IMU when it gave them, else decomposed from E = K^T F K on the
/// background); the background's median residual after the best homography (how much depth
/// the scene shows). `pure_rotation` when the rotation-only homography K R K^-1 (without K:
/// the best homography) explains the background within kRotationResidual: then the
/// translation, hence F, is not measurable and the 2-D warp is the model of the static world.
EpipolarGeometry geometry(const EpipolarSplit& s, const FeatureMatches& m, const std::optional<RelativeMotion>& motion,
                          const std::optional<cv::Matx33d>& K, std::vector<cv::Point2f>& bp,
                          std::vector<cv::Point2f>& bc, std::vector<double>& scratch) {
  constexpr double kRotationResidual = 0.3;  // pixels; the KLT/SIFT match noise is ~0.1-0.2
  EpipolarGeometry g;
  g.ok = true;
  g.points_cur = m.cur;
  if (K) g.K = *K;
  g.calibrated = K.has_value();
  if (s.static_camera || s.pure_rotation) {
    g.pure_rotation = true;
    g.source = s.static_camera ? "still" : "rotation";
    if (motion) g.R_cur_prev = motion->R_cur_prev;
    return g;
  }
  g.F_cur_prev = s.F_cur_prev;
  gather(m.prev, m.cur, s.foreground, bp, bc);
  if (bp.size() >= 8) {
    const cv::Mat H = cv::findHomography(bp, bc, cv::LMEDS);
    if (H.rows == 3 && H.cols == 3) {
      cv::Matx33d Hm;
      H.convertTo(cv::Mat(3, 3, CV_64F, Hm.val), CV_64F);
      g.homography_residual = median_transfer(Hm, bp, bc, scratch);
    }
  }
  if (motion) {
    g.R_cur_prev = motion->R_cur_prev;
    g.t_cur_prev = motion->t_cur_prev;
    g.metric = true;
    g.source = "imu";
  } else if (K && bp.size() >= 5) {
    const cv::Matx33d E = K->t() * s.F_cur_prev * *K;
    cv::Mat R, t;
    if (cv::recoverPose(cv::Mat(E), bp, bc, cv::Mat(*K), R, t) > 0) {
      R.convertTo(cv::Mat(3, 3, CV_64F, g.R_cur_prev.val), CV_64F);
      t.convertTo(cv::Mat(3, 1, CV_64F, g.t_cur_prev.val), CV_64F);
      g.source = "essential";
    } else {
      g.calibrated = false;
    }
  } else {
    g.calibrated = false;
  }
  if (g.source.empty()) g.source = "fundamental";
  const double rotation_residual =
      g.calibrated ? median_transfer(*K * g.R_cur_prev * K->inv(), bp, bc, scratch) : g.homography_residual;
  if (bp.size() >= 8 && rotation_residual < kRotationResidual) {
    g.pure_rotation = true;
    g.source = "rotation";
  }
  return g;
}

/// Harris corners and their descriptors for one image, remembered for the next pair.
struct Described {
  int index = -1;
  long stamp = 0;  // last use, for eviction
  const uchar* data = nullptr;
  cv::Size size;
  std::vector<cv::KeyPoint> keypoints;
  cv::Mat descriptors;
};

}  // namespace

struct EpipolarEstimator::Impl {
  cv::Ptr<cv::Feature2D> descriptor;
  int norm = cv::NORM_L2;  // of the descriptors
  cv::Mat raw_distances, distances;  // descriptor distances, prev x cur (reused)
  std::vector<float> column_best;
  std::vector<int> column_arg, row_arg;
  Described slot[2];
  long clock = 0;
  std::vector<cv::Point2f> corners;
  std::vector<cv::Point2f> bp, bc, refined;
  std::vector<std::uint8_t> use;
  std::vector<uchar> status;
  std::vector<float> lk_error;
  std::vector<cv::Point2f> tracked, tracked_back;
  std::vector<uchar> status_back;
  std::vector<double> scratch;
  std::vector<cv::Mat> pyr_prev, pyr_cur;
  bool sift = true;
  bool klt = false;
  float keypoint_size = 4.0f;

  explicit Impl(const EpipolarConfig& cfg)
      : norm(cfg.descriptor == FeatureKind::Orb ? cv::NORM_HAMMING : cv::NORM_L2),
        sift(cfg.descriptor == FeatureKind::Sift),
        klt(cfg.descriptor == FeatureKind::Klt) {
    keypoint_size = cfg.descriptor_size > 0 ? static_cast<float>(cfg.descriptor_size) : sift ? 4.0f : 31.0f;
    if (sift) {
      descriptor = cv::SIFT::create();
    } else if (!klt) {
      descriptor = cv::ORB::create(cfg.max_corners);
    }
  }

  /// descriptor = klt: the Harris corners of prev tracked into cur by pyramidal Lucas-Kanade
  /// (window 21, 3 levels), kept when tracking back lands within 0.5 px of the start.
  void track(const Frame& prev, const Frame& cur, const Described& a, FeatureMatches& out) {
    out.prev.clear();
    out.cur.clear();
    out.features_prev = static_cast<int>(a.keypoints.size());
    out.features_cur = 0;
    if (a.keypoints.empty()) return;
    corners.clear();
    for (const auto& k : a.keypoints) corners.push_back(k.pt);
    const cv::Size win(21, 21);
    constexpr int kLevels = 3;
    cv::buildOpticalFlowPyramid(prev.gray, pyr_prev, win, kLevels);
    cv::buildOpticalFlowPyramid(cur.gray, pyr_cur, win, kLevels);
    const cv::TermCriteria term(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 20, 0.01);
    cv::calcOpticalFlowPyrLK(pyr_prev, pyr_cur, corners, tracked, status, lk_error, win, kLevels, term);
    tracked_back = corners;
    cv::calcOpticalFlowPyrLK(pyr_cur, pyr_prev, tracked, tracked_back, status_back, lk_error, win, kLevels, term,
                             cv::OPTFLOW_USE_INITIAL_FLOW);
    const float w = static_cast<float>(cur.gray.cols - 1), h = static_cast<float>(cur.gray.rows - 1);
    for (std::size_t i = 0; i < corners.size(); ++i) {
      const cv::Point2f& q = tracked[i];
      if (!status[i] || !status_back[i] || q.x < 0 || q.y < 0 || q.x > w || q.y > h) continue;
      const float dx = tracked_back[i].x - corners[i].x, dy = tracked_back[i].y - corners[i].y;
      if (dx * dx + dy * dy > 0.25f) continue;
      out.prev.push_back(corners[i]);
      out.cur.push_back(q);
    }
    out.features_cur = static_cast<int>(out.cur.size());
  }

  /// The features of `f`, computed or remembered; never evicts `keep`.
  const Described& describe(const Frame& f, const EpipolarConfig& cfg, const Described* keep) {
    for (auto& s : slot) {
      if (s.index == f.index && s.data == f.gray.data && s.size == f.gray.size()) {
        s.stamp = ++clock;
        return s;
      }
    }
    Described& d = &slot[0] == keep ? slot[1] : &slot[1] == keep ? slot[0] : slot[0].stamp < slot[1].stamp ? slot[0] : slot[1];
    d.stamp = ++clock;
    d.index = f.index;
    d.data = f.gray.data;
    d.size = f.gray.size();
    corners.clear();
    cv::goodFeaturesToTrack(f.gray, corners, cfg.max_corners, cfg.harris_quality, cfg.min_distance, cv::noArray(),
                            3, true, cfg.harris_k);
    if (!corners.empty()) {
      // Harris maxima sit on whole pixels; sub-pixel refinement keeps the epipolar distance of
      // background features well under the 1 px threshold.
      cv::cornerSubPix(f.gray, corners, cv::Size(3, 3), cv::Size(-1, -1),
                       cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 20, 0.01));
      // Neighbouring pixel maxima often converge on the same sub-pixel corner: keep the first
      // (strongest, goodFeaturesToTrack sorts by response) of any pair closer than 1 px.
      std::size_t kept = 0;
      for (std::size_t i = 0; i < corners.size(); ++i) {
        bool dup = false;
        for (std::size_t j = 0; j < kept && !dup; ++j) {
          const float dx = corners[i].x - corners[j].x, dy = corners[i].y - corners[j].y;
          dup = dx * dx + dy * dy < 1.0f;
        }
        if (!dup) corners[kept++] = corners[i];
      }
      corners.resize(kept);
    }
    d.keypoints.clear();
    for (const auto& c : corners) d.keypoints.emplace_back(c, keypoint_size, 0.0f, 0.0f, 0);
    d.descriptors.release();
    if (!d.keypoints.empty() && descriptor) descriptor->compute(f.gray, d.keypoints, d.descriptors);
    return d;
  }

  /// Lucas-Kanade from each prev corner, started at its matched corner in cur: the cur point
  /// becomes the sub-pixel image of the prev corner itself.
  void refine(const cv::Mat& prev, const cv::Mat& cur, const EpipolarConfig& cfg, FeatureMatches& m) {
    refined = m.cur;
    cv::calcOpticalFlowPyrLK(prev, cur, m.prev, refined, status, lk_error,
                             cv::Size(cfg.refine_window, cfg.refine_window), 1,
                             cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 20, 0.01),
                             cv::OPTFLOW_USE_INITIAL_FLOW);
    std::size_t kept = 0;
    for (std::size_t i = 0; i < m.prev.size(); ++i) {
      const double shift = std::hypot(refined[i].x - m.cur[i].x, refined[i].y - m.cur[i].y);
      if (!status[i] || !(shift <= cfg.refine_max_shift)) continue;
      m.prev[kept] = m.prev[i];
      m.cur[kept] = refined[i];
      ++kept;
    }
    m.prev.resize(kept);
    m.cur.resize(kept);
  }

  void match(const Described& a, const Described& b, double ratio, FeatureMatches& out) {
    out.prev.clear();
    out.cur.clear();
    out.features_prev = static_cast<int>(a.keypoints.size());
    out.features_cur = static_cast<int>(b.keypoints.size());
    if (a.descriptors.rows < 2 || b.descriptors.rows < 2) return;
    // One distance matrix serves both directions (a BFMatcher knnMatch and a match back
    // computed it twice: ~half the estimator's matching time). Ties go to the lower index,
    // as in OpenCV's matchers.
    // (Hamming distances come as integers.)
    cv::batchDistance(a.descriptors, b.descriptors, raw_distances, -1, cv::noArray(), norm, 0);
    if (raw_distances.type() == CV_32F) distances = raw_distances;
    else raw_distances.convertTo(distances, CV_32F);
    const int na = distances.rows, nb = distances.cols;
    column_best.assign(static_cast<std::size_t>(nb), std::numeric_limits<float>::infinity());
    column_arg.assign(static_cast<std::size_t>(nb), -1);
    row_arg.assign(static_cast<std::size_t>(na), -1);
    for (int i = 0; i < na; ++i) {
      const float* d = distances.ptr<float>(i);
      float d1 = std::numeric_limits<float>::infinity(), d2 = d1;
      int j1 = -1;
      for (int j = 0; j < nb; ++j) {
        const float v = d[j];
        if (v < d1) {
          d2 = d1, d1 = v, j1 = j;
        } else if (v < d2) {
          d2 = v;
        }
        if (v < column_best[static_cast<std::size_t>(j)]) {
          column_best[static_cast<std::size_t>(j)] = v;
          column_arg[static_cast<std::size_t>(j)] = i;
        }
      }
      // Lowe's ratio test on the two nearest.
      if (j1 >= 0 && !(d1 > ratio * d2)) row_arg[static_cast<std::size_t>(i)] = j1;
    }
    for (int i = 0; i < na; ++i) {
      const int j = row_arg[static_cast<std::size_t>(i)];
      // Mutual nearest neighbours only.
      if (j < 0 || column_arg[static_cast<std::size_t>(j)] != i) continue;
      out.prev.push_back(a.keypoints[static_cast<std::size_t>(i)].pt);
      out.cur.push_back(b.keypoints[static_cast<std::size_t>(j)].pt);
    }
  }
};

EpipolarEstimator::EpipolarEstimator(const EstimatorConfig& config, std::optional<cv::Matx33d> K,
                                     std::vector<ImuSample> imu)
    : config_(config), K_(K), imu_(std::move(imu)) {
  validate(config_);
  if (!imu_.empty() && !K_) throw ConfigError("epipolar: an IMU log needs the camera intrinsics K (--intrinsics)");
  std::sort(imu_.begin(), imu_.end(), [](const ImuSample& a, const ImuSample& b) { return a.frame < b.frame; });
  impl_ = std::make_unique<Impl>(config_.epipolar);
}

EpipolarEstimator::~EpipolarEstimator() = default;

EgoMotion EpipolarEstimator::estimate(const Frame& prev, const Frame& cur) {
  const EpipolarConfig& cfg = config_.epipolar;
  const std::optional<MotionPrior> prior = std::exchange(prior_, std::nullopt);
  EgoMotion ego;
  ego.estimator = "epipolar";
  ego.warp = Warp::identity(config_.model);
  split_ = {};
  matches_.prev.clear();
  matches_.cur.clear();
  if (prev.empty() || cur.empty() || prev.size() != cur.size()) {
    ego.message = "empty frames or frames of different size";
    return ego;
  }
  const Described& a = impl_->describe(prev, cfg, nullptr);
  if (impl_->klt) {
    impl_->track(prev, cur, a, matches_);
  } else {
    const Described& b = impl_->describe(cur, cfg, &a);
    impl_->match(a, b, cfg.ratio, matches_);
    if (cfg.refine_window > 0 && !matches_.prev.empty()) impl_->refine(prev.gray, cur.gray, cfg, matches_);
  }
  ego.features = matches_.features_prev;
  ego.matches = static_cast<int>(matches_.prev.size());
  const int need = std::max(cfg.min_background, config_.features.min_correspondences);
  if (ego.matches < need) {
    ego.message = fmt::format("{} matches, need {}", ego.matches, need);
    return ego;
  }

  std::optional<RelativeMotion> motion;
  bool translation_known = true;
  if (K_ && prior) {
    motion = prior->motion;
    translation_known = prior->translation_known;
  } else if (K_ && !imu_.empty()) {
    motion = imu_motion(imu_, prev.index, cur.index);
  }
  if (motion && !translation_known) {
    // A gyroscope's rotation alone: the translation's direction from the matches (two
    // unknowns instead of the seven of a free F).
    const auto t = translation_given_rotation(*K_, motion->R_cur_prev, matches_.prev, matches_.cur,
                                              cfg.prior_threshold);
    if (t) motion->t_cur_prev = *t;
    else motion.reset();
  }
  const bool imu_still = motion && translation_known && cv::norm(motion->t_cur_prev) < cfg.static_translation;
  if (imu_still && rotation_angle(motion->R_cur_prev) * 180.0 / CV_PI < cfg.static_rotation_deg) {
    split_ = split_by_displacement(matches_.prev, matches_.cur, cfg);
  } else if (imu_still) {
    // A rotating camera that does not translate has no epipolar geometry: a static point
    // moves by the rotation-only homography K R K^-1, whatever its depth. Split by the
    // distance from it (as the static branch does by displacement).
    split_ = split_by_rotation(matches_.prev, matches_.cur, *K_ * motion->R_cur_prev * K_->inv(), cfg);
  } else {
    EpipolarConfig start = cfg;
    std::optional<cv::Matx33d> F0;
    if (motion) {
      F0 = fundamental_from_motion(*K_, *motion);
    } else if (K_) {
      // Intrinsics without an IMU: the essential matrix from RANSAC on normalised points (five
      // points per sample: better posed than the fundamental matrix's eight), as the start.
      // At ransac_threshold, as RANSAC on F: at 1 px an E that also explains part of an object
      // wins often (split accuracy 0.75 instead of 0.9+ on EpipolarScene.WorksWithoutImu).
      const cv::Mat E = cv::findEssentialMat(matches_.prev, matches_.cur, cv::Mat(*K_), cv::RANSAC,
                                             cfg.ransac_confidence, cfg.ransac_threshold);
      if (E.rows == 3 && E.cols == 3) {
        cv::Matx33d Em;
        E.convertTo(cv::Mat(3, 3, CV_64F, Em.val), CV_64F);
        const cv::Matx33d Kinv = K_->inv();
        cv::Matx33d F = Kinv.t() * Em * Kinv;
        const double n = cv::norm(F);
        if (n > 0 && std::isfinite(n)) {
          F0 = F * (1.0 / n);
          start.prior_threshold = cfg.threshold;  // a fit to these matches, not a noisy sensor
        }
      }
    }
    split_ = split_by_epipolar(matches_.prev, matches_.cur, F0, start);
    split_.used_prior = split_.used_prior && motion.has_value();
  }
  ego.points_prev = matches_.prev;
  ego.foreground = split_.foreground;
  if (!split_.ok) {
    ego.message = split_.message;
    return ego;
  }
  ego.epipolar = geometry(split_, matches_, motion, K_, impl_->bp, impl_->bc, impl_->scratch);

  // The registration warp, on background features only.
  auto& bp = impl_->bp;
  auto& bc = impl_->bc;
  gather(matches_.prev, matches_.cur, split_.foreground, bp, bc);
  // Least squares over the background (fit_warp), or over the inliers of a RANSAC homography
  // among them with epipolar.robust_warp (the dominant plane).
  auto& use = impl_->use;
  use.assign(bp.size(), 1);
  if (cfg.robust_warp && bp.size() >= 4) {
    cv::Mat inliers;
    const auto& rc = config_.ransac;
    const cv::Mat Hm = cv::findHomography(bp, bc, cv::RANSAC, rc.threshold, inliers, rc.max_iters, rc.confidence);
    if (!Hm.empty()) {
      for (int i = 0; i < inliers.rows; ++i) use[static_cast<std::size_t>(i)] = inliers.at<uchar>(i);
    }
  }
  const std::optional<Warp> warp = fit_warp(config_.model, bp, bc, use, cur.size());
  if (!warp || !cv::checkRange(cv::Mat(warp->H_cur_prev))) {
    ego.message = "the warp fit on the background failed";
    return ego;
  }
  ego.warp = *warp;
  double sum = 0;
  int used = 0;
  for (std::size_t i = 0; i < bp.size(); ++i) {
    if (!use[i]) continue;
    const cv::Point2d m = ego.warp.map(bp[i]);
    sum += std::pow(m.x - bc[i].x, 2) + std::pow(m.y - bc[i].y, 2);
    ++used;
  }
  ego.inliers = used;
  ego.rms = used > 0 ? std::sqrt(sum / used) : 0.0;
  ego.confidence = ego.matches > 0 ? static_cast<double>(split_.background_count) / ego.matches : 0.0;
  ego.ok = used >= cfg.min_background;
  if (!ego.ok) {
    ego.message = fmt::format("{} background features in the warp fit, need {}", used, cfg.min_background);
    ego.warp = Warp::identity(config_.model);
  }
  return ego;
}

std::unique_ptr<EgoMotionEstimator> make_epipolar_estimator(const EstimatorConfig& config,
                                                            std::optional<cv::Matx33d> K, std::vector<ImuSample> imu) {
  return std::make_unique<EpipolarEstimator>(config, K, std::move(imu));
}

}  // namespace egotrack
