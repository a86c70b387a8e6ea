// Three-best-match closed-form affine (seed 001, 3.1.4).
#include <gtest/gtest.h>

#include <random>

#include "egotrack/core/error.hpp"
#include "egotrack/registration/three_best.hpp"
#include "egotrack/core/warp.hpp"
#include "registration_images.hpp"

using namespace egotrack;

namespace {
const cv::Size kFrame(320, 240);

EstimatorConfig three_best(FeatureKind f = FeatureKind::Orb) {
  EstimatorConfig c;
  c.kind = EstimatorKind::ThreeBest;
  c.features.kind = f;
  return c;
}
}  // namespace

TEST(ThreeBest, RecoversAnExactAffineFromThreeExactMatches) {
  std::mt19937 rng(31);
  std::uniform_real_distribution<double> s(-0.05, 0.05), t(-10, 10);
  std::uniform_real_distribution<float> ux(0, 319), uy(0, 239);
  int tried = 0;
  for (int trial = 0; trial < 50; ++trial) {
    const Warp truth = make_warp(WarpModelKind::Affine,
                                 std::array<double, 6>{1 + s(rng), s(rng), t(rng), s(rng), 1 + s(rng), t(rng)}, kFrame);
    std::array<cv::Point2f, 3> p, q;
    for (int k = 0; k < 3; ++k) {
      p[k] = {ux(rng), uy(rng)};
      q[k] = cv::Point2f(truth.map(p[k]));
    }
    const auto w = affine_from_three(p, q, 500.0);
    const double area = 0.5 * std::abs((p[1] - p[0]).cross(p[2] - p[0]));
    if (area < 600) continue;  // the triangle in cur may be a little smaller
    ++tried;
    ASSERT_TRUE(w.has_value()) << "area " << area;
    for (int k = 0; k < 3; ++k) EXPECT_LT(cv::norm(w->map(p[k]) - cv::Point2d(q[k])), 1e-9);
    // Float inputs carry ~1e-5 px rounding; the solve must not amplify it much.
    EXPECT_LT(mean_grid_error(*w, truth, kFrame), 1e-3) << "area " << area;
  }
  EXPECT_GT(tried, 30);
}

TEST(ThreeBest, RefusesCollinearAndSmallTriangles) {
  const std::array<cv::Point2f, 3> line{cv::Point2f(10, 10), cv::Point2f(100, 55), cv::Point2f(200, 105)};
  EXPECT_FALSE(affine_from_three(line, line, 1.0).has_value());
  const std::array<cv::Point2f, 3> thin{cv::Point2f(10, 10), cv::Point2f(200, 10), cv::Point2f(100, 12)};
  EXPECT_FALSE(affine_from_three(thin, thin, 500.0).has_value());  // area 190 < 500
  EXPECT_TRUE(affine_from_three(thin, thin, 100.0).has_value());
  // fit_three_best skips near-collinear top matches and takes the next well-spread triple.
  Correspondences c;
  const Warp truth = make_warp(WarpModelKind::Affine, std::array<double, 6>{1.01, 0.02, 3, -0.02, 0.99, -2}, kFrame);
  for (auto p : {cv::Point2f(10, 10), cv::Point2f(100, 55), cv::Point2f(200, 105), cv::Point2f(300, 155),
                 cv::Point2f(50, 200)}) {
    c.prev.push_back(p);
    c.cur.emplace_back(truth.map(p));
    c.distance.push_back(float(c.distance.size()));
  }
  const EgoMotion e = fit_three_best(c, {}, kFrame);
  ASSERT_TRUE(e.ok) << e.message;
  EXPECT_LT(mean_grid_error(e.warp, truth, kFrame), 1e-3);
  EXPECT_EQ(e.inliers, 5);  // every match agrees with the triple
  EXPECT_DOUBLE_EQ(e.confidence, 1.0);
  c.prev.pop_back(), c.cur.pop_back(), c.distance.pop_back();  // all collinear now
  const EgoMotion f = fit_three_best(c, {}, kFrame);
  EXPECT_FALSE(f.ok);
  EXPECT_FALSE(f.message.empty());
}

TEST(ThreeBest, RanksByDescriptorDistance) {
  // The best three (by distance) agree on one warp; worse-ranked matches on another.
  const Warp good = make_warp(WarpModelKind::Affine, std::array<double, 6>{1, 0, 4, 0, 1, 2}, kFrame);
  const Warp bad = make_warp(WarpModelKind::Affine, std::array<double, 6>{1, 0, -9, 0, 1, 7}, kFrame);
  Correspondences c;
  const std::array<cv::Point2f, 6> pts{cv::Point2f(20, 20), cv::Point2f(300, 30), cv::Point2f(150, 220),
                                       cv::Point2f(40, 200), cv::Point2f(280, 210), cv::Point2f(160, 40)};
  for (int i = 0; i < 6; ++i) {
    c.prev.push_back(pts[i]);
    c.cur.emplace_back((i < 3 ? good : bad).map(pts[i]));
    c.distance.push_back(float(i));
  }
  ThreeBestConfig first_only;
  first_only.triples = 1;  // the seed's rule: the best three by distance, nothing else
  const EgoMotion e = fit_three_best(c, first_only, kFrame);
  ASSERT_TRUE(e.ok);
  EXPECT_LT(mean_grid_error(e.warp, good, kFrame), 1e-3);
  EXPECT_DOUBLE_EQ(e.confidence, 0.5);
}

TEST(ThreeBest, PicksTheTripleTheOtherMatchesAgreeWith) {
  // Twelve matches of one affine, but the second-best by distance is wrong (a repeated
  // pattern, a moving object): the seed's first triple contains it; of the triples tried in
  // rank order the one most matches agree with is all right.
  const Warp truth = make_warp(WarpModelKind::Affine, std::array<double, 6>{1.01, 0.01, 4, -0.01, 0.99, 2}, kFrame);
  Correspondences c;
  for (int i = 0; i < 12; ++i) {
    const cv::Point2f p(float(15 + (i * 97) % 290), float(15 + (i * 61) % 210));
    cv::Point2f q(truth.map(p));
    if (i == 1) q += cv::Point2f(9, -6);
    c.prev.push_back(p);
    c.cur.push_back(q);
    c.distance.push_back(float(i));
  }
  ThreeBestConfig first_only;
  first_only.triples = 1;
  const EgoMotion seed = fit_three_best(c, first_only, kFrame);
  ASSERT_TRUE(seed.ok);
  EXPECT_GT(mean_grid_error(seed.warp, truth, kFrame), 2.0);
  const EgoMotion e = fit_three_best(c, {}, kFrame);
  ASSERT_TRUE(e.ok);
  EXPECT_LT(mean_grid_error(e.warp, truth, kFrame), 1e-3);
  EXPECT_EQ(e.inliers, 11);
}

TEST(ThreeBest, WarpDirectionOnAKnownShift) {
  const auto [prev, cur] = test::shifted_pair(kFrame, 5, 3);
  for (auto f : {FeatureKind::Orb, FeatureKind::Sift, FeatureKind::Klt /* read as ORB */}) {
    auto est = make_estimator(three_best(f));
    EXPECT_EQ(est->name(), "three-best");
    const EgoMotion e = est->estimate(prev, cur);
    ASSERT_TRUE(e.ok) << to_string(f) << ": " << e.message;
    EXPECT_EQ(e.estimator, "three-best");
    const auto& H = e.warp.H_cur_prev;
    // Three keypoints, each within a fraction of a pixel: a loose bound that still tells
    // (+5, +3) from (-5, -3).
    EXPECT_NEAR(H(0, 2), 5.0, 1.0) << to_string(f);
    EXPECT_NEAR(H(1, 2), 3.0, 1.0) << to_string(f);
    const Warp shift = make_warp(WarpModelKind::Affine, std::array<double, 6>{1, 0, 5, 0, 1, 3}, kFrame);
    EXPECT_LT(median_grid_error(e.warp, shift, kFrame), 1.0) << to_string(f);
  }
}

TEST(ThreeBest, UniformFrameGivesNotOk) {
  const Frame a = test::make_frame(cv::Mat(kFrame, CV_8UC1, cv::Scalar(200)), 1);
  const Frame b = test::make_frame(cv::Mat(kFrame, CV_8UC1, cv::Scalar(200)), 2);
  for (auto f : {FeatureKind::Orb, FeatureKind::Sift}) {
    auto est = make_estimator(three_best(f));
    EgoMotion e;
    ASSERT_NO_THROW(e = est->estimate(a, b));
    EXPECT_FALSE(e.ok);
    EXPECT_FALSE(e.message.empty());
  }
}

// The triple gives an affine; the refit is in the configured model, so a mild homography
// (what a turning camera induces) is recovered exactly, which the affine cannot; without the
// refit only the affine is possible.
TEST(ThreeBest, RefitsInTheConfiguredModel) {
  const Warp truth = make_warp(WarpModelKind::Homography,
                               std::array<double, 8>{1.0, 0.01, 3.0, -0.01, 1.0, -2.0, 1e-4, -5e-5}, kFrame);
  Correspondences c;
  for (int y = 10; y < 240; y += 30) {
    for (int x = 10; x < 320; x += 30) {
      c.prev.emplace_back(x, y);
      c.cur.emplace_back(truth.map(cv::Point2d(x, y)));
      c.distance.push_back(float(c.distance.size()));
    }
  }
  const EgoMotion affine = fit_three_best(c, {}, kFrame, 2.0, WarpModelKind::Affine);
  const EgoMotion homography = fit_three_best(c, {}, kFrame, 2.0, WarpModelKind::Homography);
  ASSERT_TRUE(affine.ok && homography.ok);
  EXPECT_EQ(affine.warp.model, WarpModelKind::Affine);
  EXPECT_EQ(homography.warp.model, WarpModelKind::Homography);
  EXPECT_GT(mean_grid_error(affine.warp, truth, kFrame), 0.05);
  EXPECT_LT(mean_grid_error(homography.warp, truth, kFrame), 1e-3);
  EXPECT_EQ(homography.inliers, static_cast<int>(c.size()));

  EstimatorConfig config = three_best();
  config.model = WarpModelKind::Homography;
  EXPECT_NO_THROW(ThreeBestEstimator{config});
  config.three_best.refine = false;
  EXPECT_THROW(ThreeBestEstimator{config}, ConfigError);
}
