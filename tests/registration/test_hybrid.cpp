// The hybrid coarse-to-fine estimator and the checks it puts every candidate through: a step
// beyond KLT's reach is registered from the Fourier-Mellin prediction, an ordinary pair gives
// two-pass's warp, unrelated frames are not ok, and the checks reject what they should.
#include <cmath>
#include <numbers>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include "egotrack/core/warp.hpp"
#include "egotrack/registration/estimator.hpp"
#include "egotrack/registration/features.hpp"
#include "egotrack/registration/fourier_mellin.hpp"
#include "egotrack/registration/hybrid.hpp"
#include "egotrack/registration/two_pass.hpp"
#include "egotrack/registration/verification.hpp"
#include "registration_images.hpp"

using namespace egotrack;

namespace {

const cv::Size kSize{320, 240};

// A similarity about the frame centre: rotation `deg`, then shift (dx, dy).
Warp similarity_step(double deg, double dx, double dy) {
  const double t = deg * std::numbers::pi / 180.0, a = std::cos(t), b = std::sin(t);
  const double cx = (kSize.width - 1) * 0.5, cy = (kSize.height - 1) * 0.5;
  return make_similarity(a, b, cx - a * cx + b * cy + dx, cy - b * cx - a * cy + dy);
}

// prev is a crop of a large texture; cur is prev's scene seen through `w` (cur(w(p)) = prev(p)).
std::pair<Frame, Frame> stepped_pair(const Warp& w, unsigned seed = 11) {
  const int m = 80;
  const cv::Mat big = test::random_texture(kSize + cv::Size(2 * m, 2 * m), seed, 900);
  const cv::Matx33d shift(1, 0, m, 0, 1, m, 0, 0, 1);  // frame pixels -> big pixels
  cv::Mat prev, cur;
  cv::warpPerspective(big, prev, cv::Mat(shift), kSize, cv::INTER_LINEAR | cv::WARP_INVERSE_MAP);
  // cur(q) = big(shift * w^-1 q)
  cv::warpPerspective(big, cur, cv::Mat(shift * w.H_cur_prev.inv()), kSize, cv::INTER_LINEAR | cv::WARP_INVERSE_MAP);
  return {test::make_frame(prev, 1), test::make_frame(cur, 2)};
}

EstimatorConfig config_of(EstimatorKind kind) {
  EstimatorConfig c;
  c.kind = kind;
  return c;
}

TEST(Hybrid, RegistersAStepBeyondKltsReach) {
  const Warp truth = similarity_step(10.0, 60.0, -45.0);
  const auto [prev, cur] = stepped_pair(truth);
  const EgoMotion m = make_estimator(config_of(EstimatorKind::Hybrid))->estimate(prev, cur);
  ASSERT_TRUE(m.ok) << m.message;
  EXPECT_LT(mean_grid_error(m.warp, truth, kSize), 0.3);
  // Two-pass (KLT from no motion) started from T0 on all does not register this pair; started
  // from RANSAC's consensus (the default) it comes within 0.32 px on the few tracks LK got right.
  EstimatorConfig plain = config_of(EstimatorKind::TwoPass);
  plain.two_pass.consensus_threshold = 0;
  const EgoMotion t = make_estimator(plain)->estimate(prev, cur);
  EXPECT_TRUE(!t.ok || mean_grid_error(t.warp, truth, kSize) > 1.0) << mean_grid_error(t.warp, truth, kSize);
}

TEST(Hybrid, PredictedKltTracksTheStep) {
  const Warp truth = similarity_step(8.0, 34.0, -22.0);
  const auto [prev, cur] = stepped_pair(truth);
  CorrespondenceFinder finder(FeatureConfig{});
  const Correspondences& c = finder.find(prev, cur, similarity_step(7.0, 31.0, -20.0));  // a coarse guess
  ASSERT_GT(c.size(), 0.6 * c.features);
  int close = 0;
  for (std::size_t i = 0; i < c.size(); ++i) {
    const cv::Point2d d = truth.map(c.prev[i]) - cv::Point2d(c.cur[i]);
    close += std::hypot(d.x, d.y) < 1.0;
  }
  EXPECT_GT(close, 0.8 * static_cast<double>(c.size()));
  // The same corners again from another start: the same count of features, no new detection.
  const int features = c.features;
  EXPECT_EQ(finder.track_again(truth).features, features);
}

TEST(Hybrid, AnOrdinaryPairGivesTwoPassWarp) {
  const auto [prev, cur] = test::shifted_pair(kSize, 3, -2);
  const EgoMotion h = make_estimator(config_of(EstimatorKind::Hybrid))->estimate(prev, cur);
  const EgoMotion t = make_estimator(config_of(EstimatorKind::TwoPass))->estimate(prev, cur);
  ASSERT_TRUE(h.ok && t.ok) << h.message << t.message;
  EXPECT_LT(mean_grid_error(h.warp, t.warp, kSize), 1e-9);
}

TEST(Hybrid, UnrelatedFramesAreNotOk) {
  const Frame a = test::make_frame(test::random_texture(kSize, 3, 900), 1);
  const Frame b = test::make_frame(test::random_texture(kSize, 4, 900), 2);
  const EgoMotion m = make_estimator(config_of(EstimatorKind::Hybrid))->estimate(a, b);
  EXPECT_FALSE(m.ok);
  EXPECT_NE(m.message.find("no candidate"), std::string::npos) << m.message;
  EXPECT_LT(mean_grid_error(m.warp, Warp::identity(m.warp.model), kSize), 1e-12);
}

TEST(Hybrid, WithRansacAsTheFineFitToo) {
  EstimatorConfig c = config_of(EstimatorKind::Hybrid);
  c.hybrid.fine = FineFit::Ransac;
  c.hybrid.always_coarse = true;
  const Warp truth = similarity_step(-6.0, -28.0, 30.0);
  const auto [prev, cur] = stepped_pair(truth, 5);
  const EgoMotion m = make_estimator(c)->estimate(prev, cur);
  ASSERT_TRUE(m.ok) << m.message;
  EXPECT_LT(mean_grid_error(m.warp, truth, kSize), 0.3);
}

TEST(Verification, RejectsWhatItShould) {
  Correspondences c;
  for (int i = 0; i < 40; ++i) {
    c.prev.emplace_back(8.f * i, 5.f * i);
    c.cur.emplace_back(8.f * i, 5.f * i);
    c.distance.push_back(0);
  }
  c.features = 50;
  EgoMotion m;
  m.ok = true;
  m.warp = Warp::identity();
  m.matches = 40;
  m.inliers = 36;
  const VerifyConfig v;
  EXPECT_FALSE(check_motion({&m, &c, true, nullptr}, kSize, v).has_value());
  c.features = 400;  // 40 of 400 corners tracked
  EXPECT_TRUE(check_motion({&m, &c, true, nullptr}, kSize, v).has_value());
  EXPECT_FALSE(check_motion({&m, &c, false, nullptr}, kSize, v).has_value()) << "descriptors: no tracked share";
  c.features = 50;
  m.inliers = 10;  // 10 of 40: few and a small share
  EXPECT_TRUE(check_motion({&m, &c, true, nullptr}, kSize, v).has_value());
  m.inliers = 36;
  const Warp far = similarity_step(0.0, 5.0, 0.0);
  EXPECT_TRUE(check_motion({&m, &c, true, &far}, kSize, v).has_value());
  const Warp near = similarity_step(0.0, 1.0, 0.0);
  EXPECT_FALSE(check_motion({&m, &c, true, &near}, kSize, v).has_value());
  m.ok = false;
  EXPECT_TRUE(check_motion({&m, &c, true, nullptr}, kSize, v).has_value());
}

// A pan of nearly half the frame (a 6-frame stride of a fast pan, as on DAVIS drift-straight and
// scooter-black): LK from no motion cannot reach it and only half of prev is still in view.
TEST(Verification, SharesCountOnlyWhatTheWarpKeepsInView) {
  const auto [prev, cur] = test::shifted_pair(kSize, 150, 0);
  const Warp truth = make_similarity(1, 0, 150, 0);
  Correspondences c;
  for (int i = 0; i < 45; ++i) {  // 45 tracks of 200 corners, all in the shared view
    c.prev.emplace_back(4.f * i, 5.f * i);
    c.cur.emplace_back(4.f * i + 150, 5.f * i);
    c.distance.push_back(0);
  }
  c.features = 200;
  EgoMotion m;
  m.ok = true;
  m.warp = truth;
  m.matches = 45;
  m.inliers = 40;
  const VerifyConfig v;
  // Without the frames: 45 of 200 corners is below 30 %.
  EXPECT_TRUE(check_motion({&m, &c, true, nullptr}, kSize, v).has_value());
  // With them: 45 of the ~106 corners in the 53 % of prev that stays in view.
  const auto why = check_motion({&m, &c, true, nullptr, &prev.gray, &cur.gray}, kSize, v);
  EXPECT_FALSE(why.has_value()) << *why;
  const PhotometricResidual r = photometric_residual(truth, prev.gray, cur.gray);
  EXPECT_NEAR(r.shared, 170.0 / 320.0, 0.03);
  EXPECT_LT(r.warped, 1.0);
  EXPECT_LE(r.warped, r.still);
}

TEST(Verification, PhotometricCheckRefusesAWarpThatExplainsNoMoreThanNoMotion) {
  const auto [prev, cur] = test::shifted_pair(kSize, 40, 10);
  const VerifyConfig v;
  const Warp truth = make_similarity(1, 0, 40, 10);
  const Warp wrong = make_similarity(1, 0, 25, -5);
  const auto fails = [&](const Warp& w) {
    return photometric_failure(w, photometric_residual(w, prev.gray, cur.gray), kSize, v).has_value();
  };
  EXPECT_FALSE(fails(truth));
  EXPECT_TRUE(fails(wrong));
  // Below residual_min_motion the check is not made (the ratio would be noise).
  EXPECT_FALSE(fails(make_similarity(1, 0, 1, 0)));
  VerifyConfig off = v;
  off.max_residual_ratio = 0;
  EXPECT_FALSE(photometric_failure(wrong, photometric_residual(wrong, prev.gray, cur.gray), kSize, off).has_value());
}

// The estimators on KLT try ORB matching + RANSAC before writing ok = false.
TEST(Verification, TwoPassFallsBackToDescriptorsBeyondKltsReach) {
  const auto [prev, cur] = test::shifted_pair(kSize, 150, 0);
  const Warp truth = make_similarity(1, 0, 150, 0);
  EstimatorConfig plain = config_of(EstimatorKind::TwoPass);
  plain.verify.fallback = false;
  const EgoMotion before = make_estimator(plain)->estimate(prev, cur);
  EXPECT_TRUE(!before.ok || mean_grid_error(before.warp, truth, kSize) > 5.0);
  for (const EstimatorKind kind : {EstimatorKind::TwoPass, EstimatorKind::Ransac, EstimatorKind::Hybrid}) {
    const EgoMotion m = make_estimator(config_of(kind))->estimate(prev, cur);
    ASSERT_TRUE(m.ok) << to_string(kind) << ": " << m.message;
    // The part of prev in view: the grid error over the shared strip (ORB's keypoints are off by
    // up to ~1 px on coarse pyramid levels).
    EXPECT_LT(std::abs(m.warp.map({100, 120}).x - 250), 1.5) << to_string(kind);
    EXPECT_LT(std::abs(m.warp.map({100, 120}).y - 120), 1.5) << to_string(kind);
  }
}

// A fit two-pass believes (its own checks) that explains the pair no better than no motion is
// refused and the fallback is tried: here unrelated frames, neither gives a warp.
TEST(Verification, UnrelatedFramesStayNotOkWithTheFallback) {
  const Frame a = test::make_frame(test::random_texture(kSize, 3, 900), 1);
  const Frame b = test::make_frame(test::random_texture(kSize, 4, 900), 2);
  const EgoMotion m = make_estimator(config_of(EstimatorKind::TwoPass))->estimate(a, b);
  EXPECT_FALSE(m.ok);
  EXPECT_NE(m.message.find("orb + ransac"), std::string::npos) << m.message;
}

}  // namespace
