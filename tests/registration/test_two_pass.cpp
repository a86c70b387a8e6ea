// Two-pass (iterated) least squares: outlier rejection, warp direction, failure as a value,
// and the estimator factory.
#include <gtest/gtest.h>

#include <random>

#include "egotrack/core/error.hpp"
#include "egotrack/registration/features.hpp"
#include "egotrack/registration/two_pass.hpp"
#include "egotrack/core/warp.hpp"
#include "registration_images.hpp"

using namespace egotrack;

namespace {

const cv::Size kFrame(320, 240);

// N correspondences of an affine camera motion with 0.3 px noise, of which `outlier_share`
// sit on three independently moving objects (coherent outliers, the hard kind: each object
// moves 8-25 px against the background).
Correspondences with_moving_objects(const Warp& truth, double outlier_share, std::mt19937& rng, int n = 300) {
  std::uniform_real_distribution<float> ux(0, float(kFrame.width - 1)), uy(0, float(kFrame.height - 1));
  std::uniform_real_distribution<float> shift(8, 25), sign(-1, 1);
  std::normal_distribution<float> noise(0, 0.3f);
  std::array<cv::Point2f, 3> object_motion;
  for (auto& m : object_motion) m = {shift(rng) * (sign(rng) < 0 ? -1.f : 1.f), shift(rng) * (sign(rng) < 0 ? -1.f : 1.f)};
  Correspondences c;
  for (int i = 0; i < n; ++i) {
    const cv::Point2f p(ux(rng), uy(rng));
    cv::Point2f q = cv::Point2f(truth.map(p)) + cv::Point2f(noise(rng), noise(rng));
    if (i < outlier_share * n) q += object_motion[static_cast<std::size_t>(i % 3)];
    c.prev.push_back(p);
    c.cur.push_back(q);
    c.distance.push_back(0);
  }
  c.features = n;
  return c;
}

Warp camera_motion(std::mt19937& rng) {
  std::uniform_real_distribution<double> s(-0.03, 0.03), t(-8, 8);
  return make_warp(WarpModelKind::Affine,
                   std::array<double, 6>{1 + s(rng), s(rng), t(rng), s(rng), 1 + s(rng), t(rng)}, kFrame);
}

EstimatorConfig config_for(FeatureKind f, WarpModelKind m) {
  EstimatorConfig c;
  c.kind = EstimatorKind::TwoPass;
  c.features.kind = f;
  c.model = m;
  return c;
}

}  // namespace

TEST(TwoPass, KeepsAccuracyWithThirtyPercentOutliersWhereOneLsqPassFails) {
  std::mt19937 rng(21);
  const TwoPassConfig cfg;
  for (int trial = 0; trial < 10; ++trial) {
    const Warp truth = camera_motion(rng);
    const Correspondences c = with_moving_objects(truth, 0.30, rng);
    const auto single = fit_least_squares<AffineModel>(c.prev, c.cur);
    ASSERT_TRUE(single.has_value());
    const EgoMotion e = fit_two_pass(c, WarpModelKind::Affine, cfg, kFrame);
    ASSERT_TRUE(e.ok) << e.message;
    const double single_err = mean_grid_error(*single, truth, kFrame);
    const double two_pass_err = mean_grid_error(e.warp, truth, kFrame);
    EXPECT_GT(single_err, 1.0) << "trial " << trial << ": one LSQ pass should be pulled off by the objects";
    EXPECT_LT(two_pass_err, 0.1) << "trial " << trial;
    EXPECT_NEAR(e.inliers, 210, 10);
    EXPECT_EQ(e.matches, 300);
    EXPECT_NEAR(e.confidence, 0.7, 0.04);
    EXPECT_LT(e.rms, 0.6);  // 0.3 px per axis: RMS of the 2-D residual ~0.42
  }
}

TEST(TwoPass, EveryLinearModelRejectsTheOutliers) {
  std::mt19937 rng(22);
  const Warp truth = camera_motion(rng);
  const Correspondences c = with_moving_objects(truth, 0.30, rng, 400);
  for (auto m : {WarpModelKind::Similarity, WarpModelKind::Affine, WarpModelKind::Bilinear,
                 WarpModelKind::PseudoPerspective, WarpModelKind::Homography}) {
    const EgoMotion e = fit_two_pass(c, m, {}, kFrame);
    ASSERT_TRUE(e.ok) << to_string(m) << ": " << e.message;
    EXPECT_EQ(e.warp.model, m);
    // The similarity cannot express the shear of the truth; the rest must be near exact.
    EXPECT_LT(mean_grid_error(e.warp, truth, kFrame), m == WarpModelKind::Similarity ? 6.0 : 0.2) << to_string(m);
  }
}

TEST(TwoPass, FailsAsAValueOnTooFewCorrespondences) {
  Correspondences c;
  c.prev = {{1, 1}, {5, 1}};
  c.cur = c.prev;
  c.distance = {0, 0};
  const EgoMotion e = fit_two_pass(c, WarpModelKind::Affine, {}, kFrame);
  EXPECT_FALSE(e.ok);
  EXPECT_FALSE(e.message.empty());
  EXPECT_EQ(e.warp.params, Warp::identity(WarpModelKind::Affine).params);
}

TEST(TwoPass, WarpDirectionOnAKnownShift) {
  // cur = prev shifted by (+5, +3): H_cur_prev must translate by (+5, +3), never (-5, -3).
  const auto [prev, cur] = test::shifted_pair(kFrame, 5, 3);
  for (auto f : {FeatureKind::Klt, FeatureKind::Orb, FeatureKind::Sift}) {
    for (auto m : {WarpModelKind::Similarity, WarpModelKind::Affine, WarpModelKind::Bilinear,
                   WarpModelKind::PseudoPerspective, WarpModelKind::Homography}) {
      auto est = make_estimator(config_for(f, m));
      EXPECT_EQ(est->name(), "two-pass");
      const EgoMotion e = est->estimate(prev, cur);
      ASSERT_TRUE(e.ok) << to_string(f) << "/" << to_string(m) << ": " << e.message;
      EXPECT_EQ(e.estimator, "two-pass");
      EXPECT_GT(e.features, 50);
      const auto& H = e.warp.H_cur_prev;
      // KLT tracks are sub-pixel exact on an integer shift; ORB / SIFT keypoints on coarser
      // pyramid levels are not, so they get a looser (still sign-telling) bound.
      const double tol = f == FeatureKind::Klt ? 0.1 : 0.5;
      EXPECT_NEAR(H(0, 2) / H(2, 2), 5.0, tol) << to_string(f) << "/" << to_string(m);
      EXPECT_NEAR(H(1, 2) / H(2, 2), 3.0, tol) << to_string(f) << "/" << to_string(m);
      const Warp shift = make_warp(WarpModelKind::Affine, std::array<double, 6>{1, 0, 5, 0, 1, 3}, kFrame);
      EXPECT_LT(mean_grid_error(e.warp, shift, kFrame), tol) << to_string(f) << "/" << to_string(m);
    }
  }
}

TEST(TwoPass, UniformFrameGivesNotOk) {
  const Frame blank = test::make_frame(cv::Mat(kFrame, CV_8UC1, cv::Scalar(90)), 1);
  const Frame blank2 = test::make_frame(cv::Mat(kFrame, CV_8UC1, cv::Scalar(90)), 2);
  for (auto f : {FeatureKind::Klt, FeatureKind::Orb, FeatureKind::Sift}) {
    auto est = make_estimator(config_for(f, WarpModelKind::Affine));
    EgoMotion e;
    ASSERT_NO_THROW(e = est->estimate(blank, blank2));
    EXPECT_FALSE(e.ok) << to_string(f);
    EXPECT_FALSE(e.message.empty());
    EXPECT_EQ(e.warp.H_cur_prev, cv::Matx33d::eye());
  }
  auto est = make_estimator(config_for(FeatureKind::Klt, WarpModelKind::Affine));
  EXPECT_FALSE(est->estimate(Frame{}, blank).ok);
}

TEST(TwoPass, ResultDoesNotDependOnTheCache) {
  // Consecutive pairs through one estimator (the pyramid of f2 is reused) equal a fresh
  // estimator on the second pair alone.
  const cv::Mat big = test::random_texture(kFrame + cv::Size(40, 40), 3, 600);
  const Frame f1 = test::make_frame(big(cv::Rect(20, 20, 320, 240)), 1);
  const Frame f2 = test::make_frame(big(cv::Rect(18, 19, 320, 240)), 2);
  const Frame f3 = test::make_frame(big(cv::Rect(15, 17, 320, 240)), 3);
  for (auto f : {FeatureKind::Klt, FeatureKind::Orb}) {
    auto a = make_estimator(config_for(f, WarpModelKind::Affine));
    auto b = make_estimator(config_for(f, WarpModelKind::Affine));
    ASSERT_TRUE(a->estimate(f1, f2).ok);
    const EgoMotion ea = a->estimate(f2, f3);
    const EgoMotion eb = b->estimate(f2, f3);
    ASSERT_TRUE(ea.ok && eb.ok);
    EXPECT_EQ(ea.warp.params, eb.warp.params) << to_string(f);
    EXPECT_EQ(ea.inliers, eb.inliers);
  }
}

TEST(TwoPass, ExcludedRegionsKeepAMajorityObjectOutOfTheFit) {
  // The background moves (+3, +2); an object covering the left 55 % of the frame moves
  // (+9, +2). Left alone, the fit follows the object (it holds most features); with the
  // object's region excluded, it follows the background. Both feature kinds, and RANSAC.
  const cv::Mat big = test::random_texture(kFrame + cv::Size(40, 40), 5, 600);
  const Frame prev = test::make_frame(big(cv::Rect(20, 20, 320, 240)).clone(), 1);
  cv::Mat cur_gray = big(cv::Rect(17, 18, 320, 240)).clone();
  big(cv::Rect(11, 18, 176, 240)).copyTo(cur_gray(cv::Rect(0, 0, 176, 240)));
  const Frame cur = test::make_frame(cur_gray, 2);
  const Warp background = make_warp(WarpModelKind::Affine, std::array<double, 6>{1, 0, 3, 0, 1, 2}, kFrame);
  const std::vector<cv::Rect2d> object{{0, 0, 185, 240}};
  for (auto kind : {EstimatorKind::TwoPass, EstimatorKind::Ransac}) {
    for (auto f : {FeatureKind::Klt, FeatureKind::Orb}) {
      auto config = config_for(f, WarpModelKind::Affine);
      config.kind = kind;
      auto plain = make_estimator(config);
      const EgoMotion followed = plain->estimate(prev, cur);
      auto excluding = make_estimator(config);
      excluding->set_excluded_regions(object);
      const EgoMotion e = excluding->estimate(prev, cur);
      ASSERT_TRUE(e.ok) << to_string(f) << ": " << e.message;
      const std::string what = std::string(to_string(kind)) + "/" + std::string(to_string(f));
      EXPECT_GT(mean_grid_error(followed.warp, background, kFrame), 2.0) << what << ": the object should win unexcluded";
      // ORB's keypoints come mostly from the object here (24 of 137 matches are left), so its
      // background fit is coarser; it must still leave the object.
      EXPECT_LT(mean_grid_error(e.warp, background, kFrame), f == FeatureKind::Klt ? 0.5 : 3.0) << what;
      EXPECT_LT(mean_grid_error(e.warp, background, kFrame), 0.5 * mean_grid_error(followed.warp, background, kFrame))
          << what;
      EXPECT_LT(e.matches, followed.matches) << what;
      // Clearing the regions brings the plain behaviour back.
      excluding->set_excluded_regions({});
      EXPECT_GT(mean_grid_error(excluding->estimate(prev, cur).warp, background, kFrame), 2.0) << what;
    }
  }
}

TEST(Correspondences, CornerGridGivesAFaintBackgroundItsShare) {
  // A strongly textured object covers the left quarter of the frame, the background has a
  // faint texture (contrast 0.4). The strongest corners anywhere crowd onto the object; over
  // a 4x4 grid (the default) each cell's quota gives the background close to its share of
  // the frame (75 %). Measured: 107 of 186 correspondences on the background without the grid
  // (58 %), 131 of 186 with it (70 %).
  cv::Mat faint = test::random_texture(kFrame + cv::Size(40, 40), 5, 600);
  faint.convertTo(faint, CV_8U, 0.4, 77);
  const cv::Mat strong = test::random_texture(kFrame + cv::Size(40, 40), 9, 600);
  cv::Mat prev_gray = faint(cv::Rect(20, 20, 320, 240)).clone();
  strong(cv::Rect(20, 20, 80, 240)).copyTo(prev_gray(cv::Rect(0, 0, 80, 240)));
  cv::Mat cur_gray = faint(cv::Rect(17, 18, 320, 240)).clone();  // background (+3, +2)
  strong(cv::Rect(11, 18, 89, 240)).copyTo(cur_gray(cv::Rect(0, 0, 89, 240)));  // object (+9, +2)
  const Frame prev = test::make_frame(prev_gray, 1), cur = test::make_frame(cur_gray, 2);
  double share[2] = {0, 0};
  for (const int grid : {0, 4}) {
    FeatureConfig fc;
    fc.grid = grid;
    CorrespondenceFinder finder(fc);
    const Correspondences& c = finder.find(prev, cur);
    ASSERT_GT(c.prev.size(), 150U) << "grid " << grid;
    EXPECT_EQ(c.features, fc.max_features) << "grid " << grid;
    int background = 0;
    for (const auto& p : c.prev) background += p.x >= 90 ? 1 : 0;
    share[grid > 0] = static_cast<double>(background) / static_cast<double>(c.prev.size());
  }
  EXPECT_LT(share[0], 0.62);
  EXPECT_GT(share[1], 0.66);
  EXPECT_GT(share[1], share[0] + 0.08);
}

TEST(TwoPass, ConsensusStartFindsTheBackgroundBesideALargeObject) {
  // The scene above: a strongly textured object on the left quarter moving (+9, +2) over a
  // faint background moving (+3, +2). T0 on all correspondences is a compromise between the
  // two motions whose residuals neither the trimmed refits nor the thresholds separate
  // (measured 3.05-3.18 px off the background); started from RANSAC's consensus the passes
  // stay on the background.
  cv::Mat faint = test::random_texture(kFrame + cv::Size(40, 40), 5, 600);
  faint.convertTo(faint, CV_8U, 0.4, 77);
  const cv::Mat strong = test::random_texture(kFrame + cv::Size(40, 40), 9, 600);
  cv::Mat prev_gray = faint(cv::Rect(20, 20, 320, 240)).clone();
  strong(cv::Rect(20, 20, 80, 240)).copyTo(prev_gray(cv::Rect(0, 0, 80, 240)));
  cv::Mat cur_gray = faint(cv::Rect(17, 18, 320, 240)).clone();
  strong(cv::Rect(11, 18, 89, 240)).copyTo(cur_gray(cv::Rect(0, 0, 89, 240)));
  const Frame prev = test::make_frame(prev_gray, 1), cur = test::make_frame(cur_gray, 2);
  const Warp background = make_warp(WarpModelKind::Affine, std::array<double, 6>{1, 0, 3, 0, 1, 2}, kFrame);
  CorrespondenceFinder finder(FeatureConfig{});
  const Correspondences c = finder.find(prev, cur);
  TwoPassConfig plain;
  plain.consensus_threshold = 0;
  const EgoMotion from_all = fit_two_pass(c, WarpModelKind::Affine, plain, kFrame);
  const EgoMotion from_consensus = fit_two_pass(c, WarpModelKind::Affine, TwoPassConfig{}, kFrame);
  ASSERT_TRUE(from_all.ok && from_consensus.ok);
  EXPECT_GT(mean_grid_error(from_all.warp, background, kFrame), 1.0);
  EXPECT_LT(mean_grid_error(from_consensus.warp, background, kFrame), 0.1);
  EXPECT_GT(from_consensus.inliers, from_all.inliers);
}

TEST(TwoPass, ConsensusStartChangesNothingWhereTheStartsAgree) {
  // 30 % coherent outliers on three fast objects: both starts reach the same inlier set, so
  // the result is the plain start's to the last bit.
  std::mt19937 rng(7);
  const Warp truth = make_warp(WarpModelKind::Affine, std::array<double, 6>{1.01, 0.02, 4, -0.015, 0.99, -3}, kFrame);
  for (int trial = 0; trial < 5; ++trial) {
    const Correspondences c = with_moving_objects(truth, 0.3, rng);
    TwoPassConfig plain;
    plain.consensus_threshold = 0;
    const EgoMotion a = fit_two_pass(c, WarpModelKind::Affine, plain, kFrame);
    const EgoMotion b = fit_two_pass(c, WarpModelKind::Affine, TwoPassConfig{}, kFrame);
    ASSERT_TRUE(a.ok && b.ok);
    EXPECT_EQ(a.inliers, b.inliers) << trial;
    EXPECT_LT(mean_grid_error(a.warp, b.warp, kFrame), 1e-9) << trial;
  }
}

TEST(TwoPass, RunsThatDisagreeBeyondTheNoiseAreJudgedByCost) {
  // The big-step false ok (docs/registration.md, sessions 8-9): one run is the camera's motion
  // (a shift), the other the same shift with a perspective row bent about the frame's centre
  // so that it also fits 8 points near the left and right edges. On the 80 points in the
  // middle the bent warp is within the threshold t (0.5 px, the floor, for an exact first run)
  // but off by up to 0.38 px, so more correspondences agree with it (88 against 80) while it
  // fits worse: MSAC cost 2.9 against 8 x t^2 = 2.0. Over the frame the two warps differ by
  // more than t: the choice moves the registration beyond its noise, and the cost decides.
  const cv::Matx33d shift(1, 0, 10, 0, 1, 5, 0, 0, 1);
  const cv::Matx33d to_centre(1, 0, -160, 0, 1, -120, 0, 0, 1), back(1, 0, 160, 0, 1, 120, 0, 0, 1);
  const cv::Matx33d bend(1, 0, 0, 0, 1, 0, 1.5e-4, 0, 1);
  const cv::Matx33d bent_h = shift * back * bend * to_centre;
  auto warp_of = [](const cv::Matx33d& h) {
    const cv::Matx33d n = h * (1.0 / h(2, 2));
    return make_warp(WarpModelKind::Homography, std::array<double, 8>{n(0, 0), n(0, 1), n(0, 2), n(1, 0), n(1, 1),
                                                                        n(1, 2), n(2, 0), n(2, 1)},
                     kFrame);
  };
  EgoMotion right, bent;
  right.ok = bent.ok = true;
  right.warp = warp_of(shift);
  bent.warp = warp_of(bent_h);
  Correspondences c;
  auto add = [&](cv::Point2f p, const Warp& w) {
    c.prev.push_back(p);
    c.cur.push_back(cv::Point2f(w.map(p)));
    c.distance.push_back(0);
  };
  for (int y = 85; y <= 155; y += 10)
    for (int x = 115; x <= 205; x += 10) add(cv::Point2f(float(x), float(y)), right.warp);
  for (int x : {10, 20, 300, 310})
    for (int y : {60, 180}) add(cv::Point2f(float(x), float(y)), bent.warp);
  c.features = static_cast<int>(c.prev.size());
  const double disagreement = mean_grid_error(right.warp, bent.warp, kFrame);
  ASSERT_GT(disagreement, 0.5);  // the premise: beyond t
  TwoPassConfig by_count;
  by_count.cost_gate = 1000;
  EXPECT_FALSE(keep_consensus_run(right, bent, c, by_count, kFrame)) << "the count prefers the bent warp";
  EXPECT_TRUE(keep_consensus_run(right, bent, c, TwoPassConfig{}, kFrame));
  EXPECT_TRUE(keep_consensus_run(right, bent, c, TwoPassConfig{}, cv::Size())) << "over the correspondences' extent";
  TwoPassConfig always_cost;
  always_cost.cost_gate = 0;
  EXPECT_TRUE(keep_consensus_run(right, bent, c, always_cost, kFrame));
  // Where the warps differ by less than the gate x t the count's choice stays.
  TwoPassConfig wide;
  wide.cost_gate = 1.01 * disagreement / 0.5;
  EXPECT_FALSE(keep_consensus_run(right, bent, c, wide, kFrame));
  // And where count and cost agree the gate does not matter.
  EXPECT_TRUE(keep_consensus_run(right, right, c, TwoPassConfig{}, kFrame) ==
              keep_consensus_run(right, right, c, by_count, kFrame));
}

TEST(EstimatorFactory, BuildsFourierMellinAndRejectsBadKeys) {
  EstimatorConfig c;
  c.kind = EstimatorKind::FourierMellin;
  EXPECT_EQ(make_estimator(c)->name(), "fourier-mellin");
  c = {};
  c.two_pass.max_passes = 1;
  EXPECT_THROW((void)make_estimator(c), ConfigError);
  c = {};
  c.kind = EstimatorKind::ThreeBest;
  c.model = WarpModelKind::Bilinear;
  c.three_best.refine = false;  // the triple alone gives only an affine
  EXPECT_THROW((void)make_estimator(c), ConfigError);
}
