// Seed 003's epipolar background split: the split itself on exact geometry, the estimator on
// rendered 3-D scenes (accuracy against the object masks, with and without the IMU, with IMU
// noise, at 20% and 50% coverage), the static-camera branch, and bad input.
//
// The comparison table of docs/epipolar.md is the disabled test EpipolarReport.Table:
//   ./build/bin/test_epipolar --gtest_also_run_disabled_tests --gtest_filter='EpipolarReport.*'
#include <cstdio>
#include <map>
#include <random>

#include <gtest/gtest.h>
#include <opencv2/calib3d.hpp>

#include "egotrack/registration/epipolar.hpp"
#include "egotrack/core/error.hpp"
#include "egotrack/synthetic/scene3d.hpp"
#include "egotrack/core/camera.hpp"
#include "egotrack/registration/imu_prior.hpp"
#include "egotrack/core/warp.hpp"

using namespace egotrack;

namespace {

// ---------- exact geometry (no images) ----------

struct Correspondences {
  std::vector<cv::Point2f> prev, cur;
  std::vector<std::uint8_t> moving;
  cv::Matx33d K, F;
};

/// Static points at random depths seen before and after a camera motion, and points that
/// move on their own by `object_step` pixels in a random direction (off their epipolar line).
Correspondences make_correspondences(int statics, int movers, double object_step, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> U(0, 1);
  std::normal_distribution<double> noise(0, 0.1);
  Correspondences c;
  c.K = cv::Matx33d(500, 0, 320, 0, 500, 240, 0, 0, 1);
  RelativeMotion m;
  m.R_cur_prev = rotation_from_vector({0.002, 0.02, -0.003});
  m.t_cur_prev = {0.15, 0.02, -0.4};
  c.F = fundamental_from_motion(c.K, m);
  auto project = [&](const cv::Vec3d& X) {
    const cv::Vec3d p = c.K * X;
    return cv::Point2f(static_cast<float>(p[0] / p[2]), static_cast<float>(p[1] / p[2]));
  };
  while (static_cast<int>(c.prev.size()) < statics + movers) {
    const bool mover = static_cast<int>(c.prev.size()) >= statics;
    const double z = 4 + 60 * U(rng);
    const cv::Vec3d X((U(rng) - 0.5) * z * 1.2, (U(rng) - 0.5) * z * 0.9, z);
    cv::Point2f a = project(X), b = project(m.R_cur_prev * X + m.t_cur_prev);
    if (a.x < 0 || a.y < 0 || a.x > 640 || a.y > 480 || b.x < 0 || b.y < 0 || b.x > 640 || b.y > 480) continue;
    if (mover) {
      // Step perpendicular-ish to the epipolar line so the mover is visible to the split.
      const cv::Vec3d l = c.F * cv::Vec3d(a.x, a.y, 1);
      const double n = std::hypot(l[0], l[1]);
      const double angle = (U(rng) - 0.5) * 1.6;  // within +-46 deg of the line normal
      const double ca = std::cos(angle), sa = std::sin(angle);
      const double nx = l[0] / n, ny = l[1] / n;
      const double sign = U(rng) < 0.5 ? -1 : 1;
      b.x += static_cast<float>(sign * object_step * (ca * nx - sa * ny));
      b.y += static_cast<float>(sign * object_step * (sa * nx + ca * ny));
    }
    a.x += static_cast<float>(noise(rng)), a.y += static_cast<float>(noise(rng));
    b.x += static_cast<float>(noise(rng)), b.y += static_cast<float>(noise(rng));
    c.prev.push_back(a);
    c.cur.push_back(b);
    c.moving.push_back(mover ? 1 : 0);
  }
  return c;
}

double agreement(const std::vector<std::uint8_t>& a, const std::vector<std::uint8_t>& b) {
  if (a.size() != b.size() || a.empty()) return 0.0;
  int same = 0;
  for (std::size_t i = 0; i < a.size(); ++i) same += (a[i] != 0) == (b[i] != 0);
  return static_cast<double>(same) / static_cast<double>(a.size());
}

// ---------- rendered scenes ----------

/// Split accuracy against the masks and registration error against the true static motion.
struct Score {
  long features = 0, correct = 0, moving = 0, moving_found = 0, undetectable = 0;
  int pairs = 0, failed = 0;
  double grid_error = 0;  // mean |warp(p) - true(p)| over a 16 px grid of background pixels
  long grid_points = 0;
  std::vector<double> grid_errors;
  [[nodiscard]] double accuracy() const { return features ? static_cast<double>(correct) / features : 0.0; }
  [[nodiscard]] double recall() const { return moving ? static_cast<double>(moving_found) / moving : 0.0; }
  [[nodiscard]] double mean_grid() const { return grid_points ? grid_error / grid_points : 0.0; }
  [[nodiscard]] double median_grid() {
    if (grid_errors.empty()) return 0.0;
    std::nth_element(grid_errors.begin(), grid_errors.begin() + grid_errors.size() / 2, grid_errors.end());
    return grid_errors[grid_errors.size() / 2];
  }
};

bool on_object(const cv::Mat& mask, cv::Point2f p) {
  const int x = std::clamp(cvRound(p.x), 0, mask.cols - 1), y = std::clamp(cvRound(p.y), 0, mask.rows - 1);
  return mask.at<uchar>(y, x) != 0;
}

/// Adds one pair: the split `foreground` of `prev_pts` (-> `cur_pts`) and the warp.
void score_pair(const Scene3dSequence& s, int frame, const std::vector<cv::Point2f>& prev_pts,
                const std::vector<cv::Point2f>& cur_pts, const std::vector<std::uint8_t>& foreground,
                const Warp& warp, Score& sc) {
  const cv::Mat& mask = s.masks[static_cast<std::size_t>(frame - 2)];
  const auto motion = imu_motion(s.imu_true, frame - 1, frame);
  const cv::Matx33d F_true = fundamental_from_motion(s.K, *motion);
  for (std::size_t i = 0; i < prev_pts.size(); ++i) {
    const bool truth = on_object(mask, prev_pts[i]);
    const bool said = foreground[i] != 0;
    ++sc.features;
    sc.correct += truth == said;
    sc.moving += truth;
    sc.moving_found += truth && said;
    // A mover whose match lies within 1 px of its true epipolar line is invisible to any split.
    if (truth && epipolar_distance(F_true, prev_pts[i], cur_pts[i]) <= 1.0) ++sc.undetectable;
  }
  for (int y = 8; y < mask.rows; y += 16) {
    for (int x = 8; x < mask.cols; x += 16) {
      const auto q = static_motion(s, frame, cv::Point2d(x, y));
      if (!q || q->x < 0 || q->y < 0 || q->x >= mask.cols || q->y >= mask.rows) continue;
      const cv::Point2d m = warp.map(cv::Point2d(x, y));
      const double e = std::hypot(m.x - q->x, m.y - q->y);
      sc.grid_error += e;
      sc.grid_errors.push_back(e);
      ++sc.grid_points;
    }
  }
  ++sc.pairs;
}

Scene3dConfig scene(CameraPath path, double coverage, int frames) {
  Scene3dConfig c;
  c.path = path;
  c.object_coverage = coverage;
  c.frames = frames;
  c.seed = 7;
  return c;
}

/// Scenes are rendered once per test program.
const Scene3dSequence& cached_scene(const Scene3dConfig& c) {
  static std::map<std::string, Scene3dSequence> cache;
  const std::string key = std::string(to_string(c.path)) + "/" + std::to_string(c.object_coverage) + "/" +
                          std::to_string(c.frames) + "/" + std::to_string(c.imu_rotation_noise_deg) + "/" +
                          std::to_string(c.imu_translation_noise) + "/" + std::to_string(c.seed);
  auto it = cache.find(key);
  if (it == cache.end()) it = cache.emplace(key, generate_scene3d(c)).first;
  return it->second;
}

EstimatorConfig epipolar_config(WarpModelKind model = WarpModelKind::Homography) {
  EstimatorConfig c;
  c.kind = EstimatorKind::Epipolar;
  c.model = model;
  return c;
}

Score run_epipolar(const Scene3dSequence& s, bool with_imu, const EstimatorConfig& cfg = epipolar_config()) {
  EpipolarEstimator est(cfg, s.K, with_imu ? s.imu : std::vector<ImuSample>{});
  Score sc;
  for (std::size_t k = 1; k < s.frames.size(); ++k) {
    const EgoMotion e = est.estimate(s.frames[k - 1], s.frames[k]);
    if (!e.ok) {
      ++sc.failed;
      continue;
    }
    EXPECT_EQ(e.points_prev.size(), e.foreground.size());
    EXPECT_EQ(e.points_prev.size(), static_cast<std::size_t>(e.matches));
    score_pair(s, static_cast<int>(k) + 1, e.points_prev, est.last_matches().cur, e.foreground, e.warp, sc);
  }
  return sc;
}

std::string describe(const Score& s) {
  char buf[200];
  std::snprintf(buf, sizeof buf, "accuracy %.4f, mover recall %.3f (%ld movers, %ld undetectable), %ld features, %d failed",
                s.accuracy(), s.recall(), s.moving, s.undetectable, s.features, s.failed);
  return buf;
}

constexpr int kFrames = 10;  // 9 pairs per scene keep the program well under 20 s

}  // namespace

// ---------- the split on exact correspondences ----------

TEST(EpipolarSplit, ExactGeometryWithPrior) {
  const auto c = make_correspondences(300, 100, 6.0, 1);
  EpipolarConfig cfg;
  const auto s = split_by_epipolar(c.prev, c.cur, c.F, cfg);
  ASSERT_TRUE(s.ok) << s.message;
  EXPECT_TRUE(s.used_prior);
  EXPECT_EQ(s.iterations, cfg.iterations);
  EXPECT_GE(agreement(s.foreground, c.moving), 0.99);
  // The refitted F agrees with the true one on the static points (sub-pixel).
  double worst = 0;
  for (std::size_t i = 0; i < c.prev.size(); ++i) {
    if (!c.moving[i]) worst = std::max(worst, epipolar_distance(s.F_cur_prev, c.prev[i], c.cur[i]));
  }
  EXPECT_LT(worst, cfg.threshold);
}

TEST(EpipolarSplit, WithoutPriorRansacFindsTheBackground) {
  const auto c = make_correspondences(300, 100, 6.0, 2);
  const auto s = split_by_epipolar(c.prev, c.cur, std::nullopt, EpipolarConfig{});
  ASSERT_TRUE(s.ok) << s.message;
  EXPECT_FALSE(s.used_prior);
  EXPECT_GE(agreement(s.foreground, c.moving), 0.98);
}

TEST(EpipolarSplit, RansacRefitFindsTheBackgroundToo) {
  // ego.epipolar.refit_ransac: the refit's outlier removal by RANSAC at threshold.
  const auto c = make_correspondences(300, 100, 6.0, 2);
  EpipolarConfig cfg;
  cfg.refit_ransac = true;
  const auto s = split_by_epipolar(c.prev, c.cur, std::nullopt, cfg);
  ASSERT_TRUE(s.ok) << s.message;
  EXPECT_EQ(s.iterations, cfg.iterations);
  EXPECT_GE(agreement(s.foreground, c.moving), 0.98);
}

TEST(EpipolarSplit, PriorHoldsWhenMoversDominate) {
  // 60% movers: RANSAC alone may take them for the background; the IMU prior does not.
  const auto c = make_correspondences(160, 240, 8.0, 3);
  const auto with_prior = split_by_epipolar(c.prev, c.cur, c.F, EpipolarConfig{});
  ASSERT_TRUE(with_prior.ok) << with_prior.message;
  EXPECT_GE(agreement(with_prior.foreground, c.moving), 0.97);
}

// The robust refit's sample count (epipolar.refit_outlier_share): the standard formula, e.g.
// Hartley & Zisserman, table 4.3 (7 points, p = 0.99: 30% outliers 54 samples, 50% 588).
TEST(EpipolarSplit, SamplesNeededIsTheStandardFormula) {
  EXPECT_EQ(samples_needed(0.99, 0.3, 7), 54);
  EXPECT_EQ(samples_needed(0.99, 0.5, 7), 588);
  EXPECT_EQ(samples_needed(0.999, 0.3, 7), 81);
  EXPECT_EQ(samples_needed(0.999, 0.45, 7), 451);  // OpenCV's LMedS assumption
  EXPECT_EQ(samples_needed(0.999, 0.0, 7), 1);
  EXPECT_GT(samples_needed(0.999, 0.9, 8), 60'000'000);
}

TEST(EpipolarSplit, TooFewCorrespondencesIsAValue) {
  const auto c = make_correspondences(6, 0, 0.0, 4);
  const auto s = split_by_epipolar(c.prev, c.cur, c.F, EpipolarConfig{});
  EXPECT_FALSE(s.ok);
  EXPECT_NE(s.message.find("need"), std::string::npos) << s.message;
}

TEST(EpipolarSplit, DisplacementBranch) {
  std::vector<cv::Point2f> a{{10, 10}, {50, 50}, {100, 20}}, b{{10.3f, 10}, {58, 50}, {100, 20.2f}};
  for (int i = 0; i < 20; ++i) {
    a.emplace_back(static_cast<float>(5 * i), 200.0f);
    b.emplace_back(static_cast<float>(5 * i) + 0.1f, 200.0f);
  }
  const auto s = split_by_displacement(a, b, EpipolarConfig{});
  ASSERT_TRUE(s.ok) << s.message;
  EXPECT_TRUE(s.static_camera);
  EXPECT_EQ(s.foreground[0], 0);
  EXPECT_EQ(s.foreground[1], 1);
  EXPECT_EQ(s.foreground[2], 0);
  EXPECT_EQ(s.background_count, 22);
}

// ---------- the estimator on rendered 3-D scenes ----------

// Issue 7: >= 97% split accuracy against the masks with objects on up to 20% of the image.
TEST(EpipolarScene, AccuracyAt20PercentWithImu) {
  for (auto path : {CameraPath::Forward, CameraPath::Turning, CameraPath::Lateral}) {
    const auto& s = cached_scene(scene(path, 0.2, kFrames));
    const Score sc = run_epipolar(s, true);
    EXPECT_EQ(sc.failed, 0) << to_string(path);
    EXPECT_GE(sc.accuracy(), 0.97) << to_string(path) << ": " << describe(sc);
    std::printf("20%% coverage, IMU, %s: %s\n", std::string(to_string(path)).c_str(), describe(sc).c_str());
    EXPECT_GT(sc.moving, sc.features / 20) << "the scene has movers";
  }
}

// Issue 7: >= 90% at 50% coverage with the IMU prior.
TEST(EpipolarScene, AccuracyAt50PercentWithImu) {
  for (auto path : {CameraPath::Forward, CameraPath::Turning, CameraPath::Lateral}) {
    const auto& s = cached_scene(scene(path, 0.5, kFrames));
    const Score sc = run_epipolar(s, true);
    EXPECT_EQ(sc.failed, 0) << to_string(path);
    EXPECT_GE(sc.accuracy(), 0.90) << to_string(path) << ": " << describe(sc);
    std::printf("50%% coverage, IMU, %s: %s\n", std::string(to_string(path)).c_str(), describe(sc).c_str());
  }
}

// A live gyroscope gives the rotation only (Tracker::set_motion_prior with translation_known =
// false, as the ROS node integrates sensor_msgs/Imu): the translation's direction is fitted to
// the matches under that rotation. Measured at 50 % coverage (forward / turning / lateral):
// accuracy 0.39 / 0.47 / 0.36 with the gyroscope, 0.17 / 0.15 / 0.16 with no prior, against a
// full IMU prior's >= 0.90 (AccuracyAt50PercentWithImu). Likely why it stays far below: a mover
// that only translates obeys the same rotation with another translation, so the two unknowns
// left cannot tell it from the background when it covers as much. Checked: never worse than
// no prior on the same scenes.
TEST(EpipolarScene, GyroRotationAloneIsNoWorseThanNoPrior) {
  for (auto path : {CameraPath::Forward, CameraPath::Turning, CameraPath::Lateral}) {
    const auto& s = cached_scene(scene(path, 0.5, kFrames));
    EpipolarEstimator est(epipolar_config(), s.K, {});
    Score sc;
    for (std::size_t k = 1; k < s.frames.size(); ++k) {
      const auto truth = imu_motion(s.imu, s.frames[k - 1].index, s.frames[k].index);
      ASSERT_TRUE(truth);
      MotionPrior prior{RelativeMotion{truth->R_cur_prev, cv::Vec3d(0, 0, 0)}, false};
      est.set_motion_prior(prior);
      const EgoMotion e = est.estimate(s.frames[k - 1], s.frames[k]);
      if (!e.ok) {
        ++sc.failed;
        continue;
      }
      EXPECT_TRUE(est.last_split().used_prior);
      score_pair(s, static_cast<int>(k) + 1, e.points_prev, est.last_matches().cur, e.foreground, e.warp, sc);
    }
    const Score none = run_epipolar(s, false);
    EXPECT_EQ(sc.failed, 0) << to_string(path);
    EXPECT_GE(sc.accuracy(), none.accuracy()) << to_string(path) << ": " << describe(sc) << " vs " << describe(none);
    std::printf("50%% coverage, %s: gyro only %s; no prior %s\n", std::string(to_string(path)).c_str(),
                describe(sc).c_str(), describe(none).c_str());
  }
}

// The prior holds for one estimate() only: the next pair without one starts from RANSAC.
TEST(EpipolarEstimator, MotionPriorHoldsForOneCall) {
  const auto& s = cached_scene(scene(CameraPath::Turning, 0.2, 3));
  EpipolarEstimator est(epipolar_config(), s.K, {});
  const auto truth = imu_motion(s.imu, 1, 2);
  ASSERT_TRUE(truth);
  est.set_motion_prior(MotionPrior{*truth, true});
  (void)est.estimate(s.frames[0], s.frames[1]);
  EXPECT_TRUE(est.last_split().used_prior);
  (void)est.estimate(s.frames[1], s.frames[2]);
  EXPECT_FALSE(est.last_split().used_prior);
}

// Issue 7: IMU noise at realistic levels costs < 2 points of accuracy, at 20% and at 50%
// coverage (where movers are most of the features and the refits must not follow those near
// their epipolar lines: epipolar.robust_refit). Realistic for a calibrated IMU between frames
// 0.1 s apart: 0.1 deg rotation noise and a 0.02 deg bias per axis (a consumer gyro integrates
// well under that), 2 cm of translation noise (5% of the step).
TEST(EpipolarScene, ImuNoiseCostsLessThanTwoPoints) {
  for (const auto& [path, coverage] : {std::pair{CameraPath::Forward, 0.2}, std::pair{CameraPath::Turning, 0.2},
                                       std::pair{CameraPath::Lateral, 0.2}, std::pair{CameraPath::Forward, 0.5},
                                       std::pair{CameraPath::Turning, 0.5}, std::pair{CameraPath::Lateral, 0.5}}) {
    const auto& clean = cached_scene(scene(path, coverage, kFrames));
    // The same images with a noisy IMU: the generator's error model (scene3d.hpp) applied to
    // the true motion here, so the six scenes are rendered once (the 20% ones with the
    // generator's own noisy IMU are EpipolarReport's rows).
    Scene3dSequence noisy = clean;
    std::mt19937 rng(17);
    std::normal_distribution<double> N(0.0, 1.0);
    const cv::Vec3d bias_deg(0.02, -0.02, 0.02);
    for (std::size_t k = 0; k < noisy.imu.size(); ++k) {
      const ImuSample& t = clean.imu_true[k];
      cv::Vec3d r, d;
      for (int i = 0; i < 3; ++i) {
        r[i] = (bias_deg[i] + 0.1 * N(rng)) * CV_PI / 180.0;
        d[i] = 0.02 * N(rng);
      }
      noisy.imu[k].q_cur_prev = matrix_to_quaternion(rotation_from_vector(r) * quaternion_to_matrix(t.q_cur_prev));
      noisy.imu[k].t_cur_prev = t.t_cur_prev + d;
    }
    const Score a = run_epipolar(clean, true), b = run_epipolar(noisy, true);
    EXPECT_EQ(b.failed, 0);
    EXPECT_LT(a.accuracy() - b.accuracy(), 0.02) << to_string(path) << " " << coverage << ": clean " << describe(a)
                                                 << "; noisy " << describe(b);
    // The noisy IMU still meets the accuracy targets.
    EXPECT_GE(b.accuracy(), coverage < 0.3 ? 0.97 : 0.90) << to_string(path) << " " << coverage << ": " << describe(b);
    std::printf("IMU noise, %s, %.0f%% coverage: clean %.4f, noisy %.4f\n", std::string(to_string(path)).c_str(),
                coverage * 100, a.accuracy(), b.accuracy());
  }
}

// Issue 7: with no IMU the estimator still works (F from RANSAC) when the background
// dominates; the IMU prior is what carries it to 50% coverage.
TEST(EpipolarScene, WorksWithoutImu) {
  for (auto path : {CameraPath::Forward, CameraPath::Lateral}) {
    const auto& s = cached_scene(scene(path, 0.2, kFrames));
    const Score sc = run_epipolar(s, false);
    EXPECT_EQ(sc.failed, 0) << to_string(path);
    EXPECT_GE(sc.accuracy(), 0.90) << to_string(path) << ": " << describe(sc);
    std::printf("20%% coverage, no IMU, %s: %s\n", std::string(to_string(path)).c_str(), describe(sc).c_str());
  }
}

// The point of the split: a warp fitted on the background beats one fitted on all matches
// when objects cover half the image.
TEST(EpipolarScene, BackgroundWarpBeatsAllMatches) {
  const auto& s = cached_scene(scene(CameraPath::Lateral, 0.5, kFrames));
  EpipolarEstimator est(epipolar_config(), s.K, s.imu);
  Score split, all;
  for (std::size_t k = 1; k < s.frames.size(); ++k) {
    const EgoMotion e = est.estimate(s.frames[k - 1], s.frames[k]);
    ASSERT_TRUE(e.ok) << e.message;
    const auto& m = est.last_matches();
    const auto w_all = fit_warp(WarpModelKind::Homography, m.prev, m.cur);
    ASSERT_TRUE(w_all);
    score_pair(s, static_cast<int>(k) + 1, m.prev, m.cur, e.foreground, e.warp, split);
    score_pair(s, static_cast<int>(k) + 1, m.prev, m.cur, e.foreground, *w_all, all);
  }
  EXPECT_LT(split.median_grid(), 0.7 * all.median_grid())
      << "background-only " << split.median_grid() << " px, all matches " << all.median_grid() << " px";
}

TEST(EpipolarScene, OrbDescriptorsWork) {
  const auto& s = cached_scene(scene(CameraPath::Forward, 0.2, kFrames));
  auto cfg = epipolar_config(WarpModelKind::Affine);
  cfg.epipolar.descriptor = FeatureKind::Orb;
  const Score sc = run_epipolar(s, true, cfg);
  EXPECT_EQ(sc.failed, 0);
  EXPECT_GE(sc.accuracy(), 0.95) << describe(sc);
}

TEST(EpipolarScene, StaticCameraBranch) {
  auto cfg = scene(CameraPath::Lateral, 0.2, 4);
  cfg.speed = 0.0;
  const auto& s = cached_scene(cfg);
  EpipolarEstimator est(epipolar_config(WarpModelKind::Affine), s.K, s.imu);
  Score sc;
  for (std::size_t k = 1; k < s.frames.size(); ++k) {
    const EgoMotion e = est.estimate(s.frames[k - 1], s.frames[k]);
    ASSERT_TRUE(e.ok) << e.message;
    EXPECT_TRUE(est.last_split().static_camera);
    // The camera did not move: the warp is (nearly) the identity.
    EXPECT_LT(cv::norm(e.warp.map({320, 240}) - cv::Point2d(320, 240)), 0.5);
    score_pair(s, static_cast<int>(k) + 1, e.points_prev, est.last_matches().cur, e.foreground, e.warp, sc);
  }
  EXPECT_GE(sc.accuracy(), 0.97) << describe(sc);
}

TEST(EpipolarEstimator, SamePairSameResultWhateverCameBefore) {
  const auto& s = cached_scene(scene(CameraPath::Turning, 0.2, kFrames));
  EpipolarEstimator est(epipolar_config(), s.K, s.imu);
  const EgoMotion first = est.estimate(s.frames[2], s.frames[3]);
  (void)est.estimate(s.frames[3], s.frames[4]);
  (void)est.estimate(s.frames[6], s.frames[7]);
  const EgoMotion again = est.estimate(s.frames[2], s.frames[3]);
  ASSERT_TRUE(first.ok);
  EXPECT_EQ(first.matches, again.matches);
  EXPECT_EQ(first.foreground, again.foreground);
  EXPECT_EQ(first.warp.params, again.warp.params);
  EXPECT_EQ(first.estimator, "epipolar");
  EXPECT_EQ(est.name(), "epipolar");
}

TEST(EpipolarEstimator, StrideUsesComposedImu) {
  // Frames 2 -> 5 (a stride of three): the IMU samples 3, 4 and 5 are composed.
  const auto& s = cached_scene(scene(CameraPath::Turning, 0.2, kFrames));
  EpipolarEstimator est(epipolar_config(), s.K, s.imu);
  const EgoMotion e = est.estimate(s.frames[1], s.frames[4]);
  ASSERT_TRUE(e.ok) << e.message;
  EXPECT_TRUE(est.last_split().used_prior);
}

TEST(EpipolarEstimator, ExpectedFailuresAreValues) {
  EpipolarEstimator est(epipolar_config(), std::nullopt, {});
  Frame blank;
  blank.index = 1;
  blank.gray = cv::Mat(240, 320, CV_8U, cv::Scalar(128));
  blank.color = cv::Mat(240, 320, CV_8UC3, cv::Scalar::all(128));
  Frame blank2 = blank;
  blank2.index = 2;
  const EgoMotion e = est.estimate(blank, blank2);
  EXPECT_FALSE(e.ok);
  EXPECT_FALSE(e.message.empty());
  EXPECT_EQ(e.warp.H_cur_prev, cv::Matx33d::eye());
  Frame empty;
  EXPECT_FALSE(est.estimate(empty, blank).ok);
}

TEST(EpipolarEstimator, BadConfigNamesTheKey) {
  auto expect_key = [](EstimatorConfig c, const std::string& key) {
    try {
      EpipolarEstimator est(c, std::nullopt, {});
      FAIL() << "no ConfigError for " << key;
    } catch (const ConfigError& e) {
      EXPECT_NE(std::string(e.what()).find(key), std::string::npos) << e.what();
    }
  };
  auto c = epipolar_config();
  c.epipolar.threshold = 0;
  expect_key(c, "epipolar.threshold");
  c = epipolar_config();
  c.epipolar.max_corners = 2;
  expect_key(c, "epipolar.max_corners");
  c = epipolar_config();
  c.epipolar.iterations = 0;
  expect_key(c, "epipolar.iterations");
  c = epipolar_config();
  c.epipolar.prior_threshold = 0.5;
  expect_key(c, "epipolar.prior_threshold");
  // An IMU without intrinsics cannot give F.
  ImuSample s;
  s.frame = 2;
  EXPECT_THROW(EpipolarEstimator(epipolar_config(), std::nullopt, {s}), ConfigError);
  // The factory builds it.
  auto est = make_estimator(epipolar_config());
  EXPECT_EQ(est->name(), "epipolar");
}

// ---------- the table of docs/epipolar.md (disabled: run on demand) ----------

TEST(EpipolarReport, DISABLED_Table) {
  std::printf("| path | coverage | method | split accuracy | mover recall | undetectable movers | grid error mean / median px | failed |\n");
  std::printf("|---|---|---|---|---|---|---|---|\n");
  for (double coverage : {0.2, 0.5}) {
    for (auto path : {CameraPath::Forward, CameraPath::Turning, CameraPath::Lateral}) {
      auto cfg = scene(path, coverage, 16);
      const auto s = generate_scene3d(cfg);
      auto noisy_cfg = cfg;
      noisy_cfg.imu_rotation_noise_deg = 0.1;
      noisy_cfg.imu_translation_noise = 0.02;
      noisy_cfg.imu_rotation_bias_deg = {0.02, -0.02, 0.02};
      const auto noisy = generate_scene3d(noisy_cfg);
      auto row = [&](const char* name, Score sc, bool has_split = true) {
        const std::string p(to_string(path));
        if (has_split) {
          std::printf("| %s | %.0f%% | %s | %.2f%% | %.1f%% | %.1f%% | %.2f / %.2f | %d |\n", p.c_str(), coverage * 100,
                      name, 100 * sc.accuracy(), 100 * sc.recall(), sc.moving ? 100.0 * sc.undetectable / sc.moving : 0.0,
                      sc.mean_grid(), sc.median_grid(), sc.failed);
        } else {
          std::printf("| %s | %.0f%% | %s | - | - | - | %.2f / %.2f | %d |\n", p.c_str(), coverage * 100, name,
                      sc.mean_grid(), sc.median_grid(), sc.failed);
        }
        std::fflush(stdout);
      };
      row("epipolar + IMU", run_epipolar(s, true));
      row("epipolar + noisy IMU", run_epipolar(noisy, true));
      row("epipolar, no IMU", run_epipolar(s, false));
      // Baselines on the same Harris+SIFT matches (LK-refined): a RANSAC homography (its
      // outliers as the "foreground") and least squares on all matches.
      EpipolarEstimator est(epipolar_config(), s.K, s.imu);
      Score ransac, lsq;
      for (std::size_t k = 1; k < s.frames.size(); ++k) {
        (void)est.estimate(s.frames[k - 1], s.frames[k]);
        const auto& m = est.last_matches();
        cv::Mat inliers;
        const cv::Mat H = cv::findHomography(m.prev, m.cur, cv::RANSAC, 1.0, inliers, 2000, 0.995);
        if (H.empty()) {
          ++ransac.failed;
          continue;
        }
        std::vector<std::uint8_t> fg(m.prev.size()), none(m.prev.size(), 0);
        for (std::size_t i = 0; i < fg.size(); ++i) fg[i] = inliers.at<uchar>(static_cast<int>(i)) ? 0 : 1;
        cv::Matx33d Hd;
        H.convertTo(cv::Mat(3, 3, CV_64F, Hd.val), CV_64F);
        Warp w = Warp::identity(WarpModelKind::Homography);
        Hd *= 1.0 / Hd(2, 2);
        for (int i = 0; i < 8; ++i) w.params[static_cast<std::size_t>(i)] = Hd.val[i];
        w.H_cur_prev = Hd;
        score_pair(s, static_cast<int>(k) + 1, m.prev, m.cur, fg, w, ransac);
        const auto w_all = fit_warp(WarpModelKind::Homography, m.prev, m.cur);
        if (w_all) score_pair(s, static_cast<int>(k) + 1, m.prev, m.cur, none, *w_all, lsq);
      }
      row("RANSAC homography on the same matches", ransac);
      row("least squares on all matches", lsq, false);
      // The registration branch's estimators, each with its own features (KLT).
      for (auto kind : {EstimatorKind::TwoPass, EstimatorKind::Ransac}) {
        EstimatorConfig ec;
        ec.kind = kind;
        ec.model = kind == EstimatorKind::TwoPass ? WarpModelKind::PseudoPerspective : WarpModelKind::Homography;
        auto other = make_estimator(ec);
        Score sc;
        for (std::size_t k = 1; k < s.frames.size(); ++k) {
          const EgoMotion e = other->estimate(s.frames[k - 1], s.frames[k]);
          if (!e.ok) {
            ++sc.failed;
            continue;
          }
          score_pair(s, static_cast<int>(k) + 1, {}, {}, {}, e.warp, sc);
        }
        const std::string name = std::string(to_string(kind)) + " (" + std::string(to_string(ec.model)) + ", KLT)";
        row(name.c_str(), sc, false);
      }
    }
  }
}
