// The RANSAC baseline.
#include <gtest/gtest.h>

#include <random>

#include "egotrack/registration/ransac.hpp"
#include "egotrack/core/warp.hpp"
#include "registration_images.hpp"

using namespace egotrack;

namespace {
const cv::Size kFrame(320, 240);

EstimatorConfig ransac(FeatureKind f, WarpModelKind m) {
  EstimatorConfig c;
  c.kind = EstimatorKind::Ransac;
  c.features.kind = f;
  c.model = m;
  return c;
}
}  // namespace

TEST(Ransac, RejectsGrossOutliersForEveryModel) {
  std::mt19937 rng(41);
  std::uniform_real_distribution<float> ux(0, 319), uy(0, 239), gross(-40, 40);
  std::normal_distribution<float> noise(0, 0.3f);
  cv::setRNGSeed(41);  // OpenCV's RANSAC draws from the global RNG
  // A mild projective camera motion every model can approximate on the frame.
  const Warp truth = make_warp(WarpModelKind::Homography,
                               std::array<double, 8>{1.01, 0.01, 4, -0.01, 0.99, -3, 0, 0}, kFrame);
  Correspondences c;
  for (int i = 0; i < 300; ++i) {
    const cv::Point2f p(ux(rng), uy(rng));
    cv::Point2f q = cv::Point2f(truth.map(p)) + cv::Point2f(noise(rng), noise(rng));
    if (i % 10 < 4) q += cv::Point2f(gross(rng), gross(rng)) + cv::Point2f(5, 5);  // 40 % outliers
    c.prev.push_back(p), c.cur.push_back(q), c.distance.push_back(0);
  }
  for (auto m : {WarpModelKind::Similarity, WarpModelKind::Affine, WarpModelKind::Bilinear,
                 WarpModelKind::PseudoPerspective, WarpModelKind::Homography}) {
    const EgoMotion e = fit_ransac(c, m, {}, kFrame);
    ASSERT_TRUE(e.ok) << to_string(m) << ": " << e.message;
    EXPECT_EQ(e.warp.model, m);
    // The similarity cannot express the 2 % anisotropy of the truth.
    EXPECT_LT(mean_grid_error(e.warp, truth, kFrame), m == WarpModelKind::Similarity ? 3.0 : 0.15) << to_string(m);
    if (m == WarpModelKind::Similarity) continue;  // its misfit drops inliers at 1 px
    EXPECT_GT(e.inliers, 150) << to_string(m);
    EXPECT_LT(e.inliers, 190) << to_string(m);
  }
}

TEST(Ransac, FailsAsAValueOnTooFewCorrespondences) {
  Correspondences c;
  c.prev = {{1, 1}, {5, 1}, {9, 9}};
  c.cur = c.prev;
  c.distance = {0, 0, 0};
  const EgoMotion e = fit_ransac(c, WarpModelKind::Homography, {}, kFrame);
  EXPECT_FALSE(e.ok);
  EXPECT_FALSE(e.message.empty());
}

TEST(Ransac, WarpDirectionOnAKnownShift) {
  const auto [prev, cur] = test::shifted_pair(kFrame, 5, 3);
  for (auto f : {FeatureKind::Klt, FeatureKind::Orb}) {
    for (auto m : {WarpModelKind::Similarity, WarpModelKind::Affine, WarpModelKind::Bilinear,
                   WarpModelKind::PseudoPerspective, WarpModelKind::Homography}) {
      auto est = make_estimator(ransac(f, m));
      EXPECT_EQ(est->name(), "ransac");
      const EgoMotion e = est->estimate(prev, cur);
      ASSERT_TRUE(e.ok) << to_string(f) << "/" << to_string(m) << ": " << e.message;
      EXPECT_EQ(e.estimator, "ransac");
      const auto& H = e.warp.H_cur_prev;
      // ORB keypoints on coarse pyramid levels are off by up to ~1 px, and a 1 px RANSAC
      // threshold lets the perspective terms of a homography absorb some of it at the
      // origin (where H's translation is read): a looser bound, still telling (+5, +3)
      // from (-5, -3). KLT tracks are sub-pixel exact on an integer shift.
      const double tol = f == FeatureKind::Klt ? 0.1 : 1.0;
      EXPECT_NEAR(H(0, 2) / H(2, 2), 5.0, tol) << to_string(f) << "/" << to_string(m);
      EXPECT_NEAR(H(1, 2) / H(2, 2), 3.0, tol) << to_string(f) << "/" << to_string(m);
    }
  }
}

TEST(Ransac, UniformFrameGivesNotOk) {
  const Frame a = test::make_frame(cv::Mat(kFrame, CV_8UC1, cv::Scalar(10)), 1);
  const Frame b = test::make_frame(cv::Mat(kFrame, CV_8UC1, cv::Scalar(10)), 2);
  for (auto f : {FeatureKind::Klt, FeatureKind::Orb, FeatureKind::Sift}) {
    auto est = make_estimator(ransac(f, WarpModelKind::Affine));
    EgoMotion e;
    ASSERT_NO_THROW(e = est->estimate(a, b));
    EXPECT_FALSE(e.ok) << to_string(f);
    EXPECT_FALSE(e.message.empty());
  }
}
