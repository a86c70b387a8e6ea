// The epipolar residual-flow evidence on a generated pair with known geometry: a textured
// plane 7.5 m away, the camera moving 0.1 m sideways (static pixels shift by 2 px along their
// horizontal epipolar lines), and patches that move on their own: across the line, along it
// toward negative depth, and along it within the range a static point could have (nearer
// than the plane but farther than min_depth), which no two-frame test can tell from static.
#include <gtest/gtest.h>

#include <string>

#include <opencv2/imgproc.hpp>

#include "egotrack/core/error.hpp"
#include "egotrack/evidence/epipolar_evidence.hpp"
#include "registration_images.hpp"

using namespace egotrack;
using egotrack::test::make_frame;

namespace {

constexpr double kF = 150.0;
const cv::Size kSize(320, 240);
const cv::Rect kAcross(30, 60, 60, 60), kBackward(130, 60, 60, 60), kWithin(230, 60, 60, 60);

cv::Mat texture() {
  cv::Mat t(kSize, CV_8U);
  cv::RNG rng(5);
  rng.fill(t, cv::RNG::UNIFORM, 0, 256);
  cv::GaussianBlur(t, t, {7, 7}, 1.5);
  return t;
}

cv::Mat shifted(const cv::Mat& t, double dx, double dy) {
  cv::Mat out;
  const cv::Matx23d A(1, 0, dx, 0, 1, dy);
  cv::warpAffine(t, out, A, t.size(), cv::INTER_LINEAR, cv::BORDER_REFLECT);
  return out;
}

/// prev = the texture; cur = it shifted 2 px right, with each patch shifted by its own motion.
std::pair<Frame, Frame> pair_of_frames() {
  const cv::Mat t = texture();
  cv::Mat cur = shifted(t, 2, 0);
  shifted(t, 2, 3)(kAcross).copyTo(cur(kAcross));      // 3 px off the epipolar line
  shifted(t, -3, 0)(kBackward).copyTo(cur(kBackward)); // along it, the wrong way (negative depth)
  shifted(t, 5, 0)(kWithin).copyTo(cur(kWithin));      // along it, as a static point at 3 m
  return {make_frame(t, 0), make_frame(cur, 1)};
}

EgoMotion lateral_motion(bool calibrated, bool pure_rotation = false) {
  EgoMotion e;
  e.ok = true;
  e.warp.model = WarpModelKind::Affine;
  e.warp.params = {1, 0, 2, 0, 1, 0, 0, 0, 0, 0};
  e.warp.H_cur_prev = cv::Matx33d(1, 0, 2, 0, 1, 0, 0, 0, 1);
  auto& g = e.epipolar;
  g.ok = true;
  g.K = cv::Matx33d(kF, 0, 159.5, 0, kF, 119.5, 0, 0, 1);
  g.calibrated = calibrated;
  g.metric = true;
  g.t_cur_prev = {0.1, 0, 0};  // x_cur = x_prev + f * 0.1 / Z
  g.F_cur_prev = cv::Matx33d(0, 0, 0, 0, 0, -1, 0, 1, 0) * (1.0 / std::sqrt(2.0));  // [t]x for t = x: rows stay
  g.pure_rotation = pure_rotation;
  return e;
}

double mean_in(const MotionEvidence& ev, cv::Rect r) {
  r.x += 10, r.y += 10, r.width -= 20, r.height -= 20;  // the patch's edges occlude
  return cv::mean(ev.diff(r))[0];
}

double background_mean(const MotionEvidence& ev) {
  cv::Mat mask(ev.diff.size(), CV_8U, cv::Scalar(255));
  for (const cv::Rect& r : {kAcross, kBackward, kWithin}) {
    mask(cv::Rect(r.x - 6, r.y - 6, r.width + 12, r.height + 12) & cv::Rect(cv::Point(), kSize)).setTo(0);
  }
  mask &= ev.valid;
  return cv::mean(ev.diff, mask)[0];
}

}  // namespace

TEST(EpipolarEvidence, FlagsMotionOffTheStaticRangeOfItsEpipolarLine) {
  const auto [prev, cur] = pair_of_frames();
  EpipolarEvidenceConfig c;
  c.min_depth = 2.0;  // static shifts 0 .. 7.5 px
  c.relative_noise = 0.0;
  EpipolarEvidence model(c);
  const MotionEvidence& ev = model.compute(prev, cur, lateral_motion(true));
  EXPECT_TRUE(ev.trusted);
  EXPECT_EQ(ev.model, "epipolar");
  EXPECT_LT(background_mean(ev), 0.05);
  EXPECT_GT(mean_in(ev, kAcross), 0.6);
  EXPECT_GT(mean_in(ev, kBackward), 0.6);
  // Moving along its line within the static range: no two-frame test can see it.
  EXPECT_LT(mean_in(ev, kWithin), 0.1);
}

TEST(EpipolarEvidence, FarFromTheNearestDepthIsMotionToo) {
  const auto [prev, cur] = pair_of_frames();
  EpipolarEvidenceConfig c;
  c.min_depth = 6.0;  // static shifts 0 .. 2.5 px: the 5 px patch moves too fast to be static
  c.relative_noise = 0.0;
  EpipolarEvidence model(c);
  const MotionEvidence& ev = model.compute(prev, cur, lateral_motion(true));
  EXPECT_LT(background_mean(ev), 0.05);
  EXPECT_GT(mean_in(ev, kWithin), 0.6);
}

TEST(EpipolarEvidence, WithoutIntrinsicsOnlyTheLineDistanceCounts) {
  const auto [prev, cur] = pair_of_frames();
  EpipolarEvidence model;
  const MotionEvidence& ev = model.compute(prev, cur, lateral_motion(false));
  EXPECT_NE(ev.model.find("fundamental"), std::string::npos) << ev.model;
  EXPECT_LT(background_mean(ev), 0.05);
  EXPECT_GT(mean_in(ev, kAcross), 0.6);
  EXPECT_LT(mean_in(ev, kBackward), 0.1);  // along the line: the weaker F-only path misses it
}

TEST(EpipolarEvidence, FallsBackToTheWarpResidualAndSaysSo) {
  const auto [prev, cur] = pair_of_frames();
  EpipolarEvidence model;
  const MotionEvidence& ev = model.compute(prev, cur, lateral_motion(true, true));
  EXPECT_NE(ev.model.find("rotation-only"), std::string::npos) << ev.model;
  EXPECT_LT(background_mean(ev), 0.05);
  for (const cv::Rect& r : {kAcross, kBackward, kWithin}) EXPECT_GT(mean_in(ev, r), 0.6);
}

TEST(EpipolarEvidence, NoEgoMotionIsUntrustedAndDifferentSizesThrow) {
  const auto [prev, cur] = pair_of_frames();
  EpipolarEvidence model;
  EgoMotion none;
  const MotionEvidence& ev = model.compute(prev, cur, none);
  EXPECT_FALSE(ev.trusted);
  EXPECT_EQ(ev.diff.size(), kSize);
  Frame small = make_frame(cv::Mat(120, 160, CV_8U, cv::Scalar(0)), 2);
  EXPECT_THROW((void)model.compute(cur, small, none), InputError);
}
