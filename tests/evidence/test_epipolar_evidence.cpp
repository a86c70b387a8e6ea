// The epipolar residual-flow evidence on a generated pair with known geometry: a textured
// plane 7.5 m away, the camera moving 0.1 m sideways (static pixels shift by 2 px along their
// horizontal epipolar lines), and patches that move on their own: across the line, along it
// toward negative depth, and along it within the range a static point could have (nearer
// than the plane but farther than min_depth), which no two-frame test can tell from static.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <filesystem>
#include <map>
#include <string>

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include "egotrack/core/error.hpp"
#include "egotrack/evidence/dense_flow.hpp"
#include "egotrack/evidence/epipolar_evidence.hpp"
#include "egotrack/io/frame_sequence.hpp"
#include "egotrack/registration/epipolar.hpp"
#include "egotrack/synthetic/planar_scene.hpp"
#include "egotrack/synthetic/scene3d.hpp"

#include <vector>
#include "registration_images.hpp"
#include "test_support.hpp"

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

// --- The ground and support bounds (a camera 1.5 m above a ground plane, driving sideways) ---

namespace {

constexpr double kHeight = 1.5, kStep = 0.1;  // x_cur = x_prev + f * kStep / Z
const cv::Rect kWalker(100, 100, 30, 80), kPost(220, 100, 30, 80);  // both stand on the ground at row 180

/// The shift of a static point at depth Z, and the ground's depth at row y.
double shift_at_depth(double z) { return kF * kStep / z; }
double ground_depth(double y) { return kF * kHeight / (y - 119.5); }

/// prev: a far wall above the horizon (row 119.5) and the ground below it, with two upright
/// boxes standing on the ground at row 180; cur: the camera moved right (each ground row
/// shifts by its depth's parallax, the wall by none), the post as a static box at its feet's
/// depth, the walker as if it were at `walker_depth` (moving along its epipolar line).
std::pair<Frame, Frame> ground_scene(double walker_depth) {
  cv::Mat world = texture(), things(kSize, CV_8U);
  cv::RNG rng(9);
  rng.fill(things, cv::RNG::UNIFORM, 0, 256);
  cv::GaussianBlur(things, things, {7, 7}, 1.5);
  cv::Mat prev = world.clone();
  things(kWalker).copyTo(prev(kWalker));
  things(kPost).copyTo(prev(kPost));
  cv::Mat map_x(kSize, CV_32F), map_y(kSize, CV_32F);
  for (int y = 0; y < kSize.height; ++y)
    for (int x = 0; x < kSize.width; ++x) {
      const double s = y > 119.5 ? shift_at_depth(ground_depth(y)) : 0.0;
      map_x.at<float>(y, x) = static_cast<float>(x - s), map_y.at<float>(y, x) = static_cast<float>(y);
    }
  cv::Mat cur;
  cv::remap(world, cur, map_x, map_y, cv::INTER_LINEAR, cv::BORDER_REFLECT);
  const double feet = ground_depth(kWalker.br().y);
  const cv::Mat walker = shifted(things, shift_at_depth(walker_depth), 0), post = shifted(things, shift_at_depth(feet), 0);
  const cv::Rect walker_to = kWalker + cv::Point(cvRound(shift_at_depth(walker_depth)), 0);
  const cv::Rect post_to = kPost + cv::Point(cvRound(shift_at_depth(feet)), 0);
  walker(walker_to).copyTo(cur(walker_to));
  post(post_to).copyTo(cur(post_to));
  return {make_frame(prev, 0), make_frame(cur, 1)};
}

/// The lateral motion with the background matches the estimator would hand on: a grid on the
/// ground (away from the boxes) and on the far wall.
EgoMotion ground_motion() {
  EgoMotion e = lateral_motion(true);
  auto& g = e.epipolar;
  for (int y = 20; y < kSize.height - 8; y += 12)
    for (int x = 12; x < kSize.width - 20; x += 16) {
      const cv::Point2f p(static_cast<float>(x), static_cast<float>(y));
      if ((kWalker + cv::Size(20, 10)).contains(p) || (kPost + cv::Size(20, 10)).contains(p)) continue;
      const double s = y > 119.5 ? shift_at_depth(ground_depth(y)) : 0.0;
      e.points_prev.push_back(p);
      g.points_cur.emplace_back(static_cast<float>(x + s), static_cast<float>(y));
      e.foreground.push_back(0);
    }
  return e;
}

}  // namespace

TEST(GroundPlane, FitsTheGroundAmongFacadePointsAndSaysWhereEachRayMeetsIt) {
  const cv::Matx33d K(250, 0, 160, 0, 250, 120, 0, 0, 1);
  const cv::Matx33d R = cv::Matx33d::eye();
  // Driving forward, points come 0.5 m nearer (at 0.1 m, most ground points move less than
  // the match noise: the plane is then not determined).
  const cv::Vec3d t(0, 0, -0.5);
  std::vector<cv::Point2f> prev, cur;
  auto add = [&](cv::Vec3d X) {
    const cv::Vec3d a = K * (X - t), b = K * X;
    prev.emplace_back(static_cast<float>(a[0] / a[2]), static_cast<float>(a[1] / a[2]));
    cur.emplace_back(static_cast<float>(b[0] / b[2]), static_cast<float>(b[1] / b[2]));
  };
  cv::RNG rng(3);
  for (int i = 0; i < 60; ++i) add({rng.uniform(-3.0, 3.0), 1.5, rng.uniform(3.0, 20.0)});     // ground
  for (int i = 0; i < 30; ++i) add({5.0, rng.uniform(0.2, 1.4), rng.uniform(3.0, 20.0)});  // a facade, low
  const std::vector<std::uint8_t> background(prev.size(), 0);
  const auto g = fit_ground_plane(prev, cur, background, K, R, t);
  ASSERT_TRUE(g.has_value());
  EXPECT_NEAR(g->n[1], 1.0, 0.01);
  EXPECT_NEAR(g->d, 1.5, 0.05);
  EXPECT_GE(g->inliers, 55);
  EXPECT_LE(g->inliers, 70);  // not the facade
  const auto z = g->depth_at(K.inv(), 160, 120 + 250 * 1.5 / 10.0);  // the row of the ground at 10 m
  ASSERT_TRUE(z.has_value());
  EXPECT_NEAR(*z, 10.0, 0.4);
  EXPECT_FALSE(g->depth_at(K.inv(), 160, 100).has_value());  // above the horizon
  // Foreground matches do not count; too few background ones give no plane.
  const std::vector<std::uint8_t> moving(prev.size(), 1);
  EXPECT_FALSE(fit_ground_plane(prev, cur, moving, K, R, t).has_value());
}

TEST(EpipolarEvidence, SupportBoundSeesAWalkerMovingAsANearerPointWould) {
  // The walker's feet are at 3.7 m; it moves as a static point at 2.2 m would (along its
  // epipolar line, nearer than its feet, farther than min_depth): inside the two-frame range,
  // but nothing static stands nearer than the ground seen below it. DIS MEDIUM: FAST's
  // coarser flow smooths the 30 px wide box's 6.8 px shift toward the ground's 3.4 px.
  const auto [prev, cur] = ground_scene(2.2);
  EpipolarEvidenceConfig c;
  c.relative_noise = 0.0;
  c.ground_margin = 0.1;
  c.flow = DisPreset::Medium;
  c.support_bound = false;
  EpipolarEvidence without(c);
  const MotionEvidence& a = without.compute(prev, cur, ground_motion());
  EXPECT_EQ(a.model, "epipolar (ground bound)");
  const double walker_without = mean_in(a, kWalker + cv::Point(4, 0));
  c.support_bound = true;
  EpipolarEvidence with(c);
  const MotionEvidence& b = with.compute(prev, cur, ground_motion());
  const double walker_with = mean_in(b, kWalker + cv::Point(4, 0));
  EXPECT_LT(walker_without, 0.15);
  EXPECT_GT(walker_with, 0.5);
  // The post stands still where its feet are: dark either way.
  EXPECT_LT(mean_in(b, kPost + cv::Point(2, 0)), 0.15);
}

TEST(EpipolarEvidence, GroundBoundSeesAWalkerMovingAsAFartherPointWould) {
  // It moves as a static point at 40 m would: beyond the ground behind its legs (4-7 m; its
  // upper body sees the ground far away or not at all, where the bound says little).
  const auto [prev, cur] = ground_scene(40.0);
  EpipolarEvidenceConfig c;
  c.relative_noise = 0.0;
  c.flow = DisPreset::Medium;
  c.ground_bound = false;
  EpipolarEvidence without(c);
  const cv::Rect legs(kWalker.x, 140, kWalker.width, 50);  // mean_in keeps rows 150-180
  const double walker_without = mean_in(without.compute(prev, cur, ground_motion()), legs);
  c.ground_bound = true;
  c.support_bound = false;
  EpipolarEvidence with(c);
  const MotionEvidence& b = with.compute(prev, cur, ground_motion());
  EXPECT_LT(walker_without, 0.15);
  EXPECT_GT(mean_in(b, legs), 0.4);
  EXPECT_LT(mean_in(b, kPost + cv::Point(2, 0)), 0.15);
}

// A measurement, not a check (docs/parallax.md, "Numbers", session 6): does the
// forward-backward check see what a walker uncovers (on it in the previous frame, background
// now: no match in the previous frame)? On a generated street (forward path, 320x240) it
// does not: those pixels' flow comes back (median error 0.34 px) better than the static
// background's (90th percentile 3 px, the near road and kerbs), so no fb tolerance removes
// the halo without removing more background. Run with --gtest_also_run_disabled_tests.
TEST(EpipolarReport, DISABLED_ForwardBackwardErrorOfUncoveredAndStaticPixels) {
  Scene3dConfig c;
  c.layout = SceneLayout::Street;
  c.path = CameraPath::Forward;
  c.size = {320, 240};
  c.frames = 8;
  c.speed = 0.1;
  c.yaw_amplitude_deg = 8.0;
  c.objects = 4;
  c.seed = 2;
  const Scene3dSequence s = generate_scene3d(c);
  DenseFlow flow(EpipolarEvidenceConfig{}.flow);
  cv::Mat err;
  std::vector<float> uncovered, still;
  for (std::size_t k = 1; k < s.frames.size(); ++k) {
    flow.compute(s.frames[k].gray, s.frames[k - 1].gray, true);  // cur -> prev, checked by prev -> cur
    forward_backward_error(flow.forward(), flow.backward(), err);
    cv::Mat near_walkers;
    cv::dilate(s.masks[k] | s.masks[k - 1], near_walkers, cv::Mat(), {-1, -1}, 12);
    const cv::Mat gone = s.masks[k - 1] & ~s.masks[k];
    for (int y = 8; y < err.rows - 8; ++y) {
      for (int x = 8; x < err.cols - 8; ++x) {
        const float e = std::min(err.at<float>(y, x), 100.0f);
        if (gone.at<uchar>(y, x)) uncovered.push_back(e);
        else if (!near_walkers.at<uchar>(y, x)) still.push_back(e);
      }
    }
  }
  ASSERT_GT(uncovered.size(), 50u);
  auto quantile = [](std::vector<float> v, double q) {
    std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(q * (v.size() - 1)), v.end());
    return v[static_cast<std::size_t>(q * (v.size() - 1))];
  };
  std::printf("forward-backward error: uncovered median %.2f px (%zu px), static median %.2f px, p90 %.2f px\n",
              quantile(uncovered, 0.5), uncovered.size(), quantile(still, 0.5), quantile(still, 0.9));
}

// --- The three-frame depth-consistency test ---

namespace {

const cv::Rect kAlong(130, 80, 50, 70);

/// Three frames of the lateral camera (static pixels shift 2 px per frame, the plane at
/// 7.5 m): a patch that moves exactly along its horizontal epipolar line, first as a static
/// point at `z1` would, then as one at `z2` (its implied depth changes by z2 - z1 per frame).
/// Both shifts lie inside the static range, so each pair alone looks static.
std::array<Frame, 3> along_line_frames(double z1, double z2) {
  const cv::Mat bg = texture();
  cv::Mat obj(kSize, CV_8U);
  cv::RNG rng(11);
  rng.fill(obj, cv::RNG::UNIFORM, 0, 256);
  cv::GaussianBlur(obj, obj, {7, 7}, 1.5);
  const double s1 = kF * 0.1 / z1, s2 = kF * 0.1 / z2;
  std::array<Frame, 3> out;
  const double bg_shift[3] = {0, 2, 4}, obj_shift[3] = {0, s1, s1 + s2};
  for (int k = 0; k < 3; ++k) {
    cv::Mat f = shifted(bg, bg_shift[k], 0);
    const cv::Mat o = shifted(obj, obj_shift[k], 0);
    const cv::Rect to = kAlong + cv::Point(cvRound(obj_shift[k]), 0);
    o(to).copyTo(f(to));
    out[static_cast<std::size_t>(k)] = make_frame(f, k);
  }
  return out;
}

}  // namespace

TEST(EpipolarEvidence, ThreeFrameTestSeesMotionAlongTheLineThatChangesTheImpliedDepth) {
  // As a static point at 2.5 m, then at 5 m (shifts 6 and 3 px, the plane's 2 px, the static
  // range 0-30 px): no two-frame test sees it; the last pair's depth predicts a 6 px shift.
  const auto f = along_line_frames(2.5, 5.0);
  const cv::Rect now = kAlong + cv::Point(9, 0);  // where the patch is in t
  EpipolarEvidenceConfig c;
  EpipolarEvidence two(c);
  c.three_frame = true;
  EpipolarEvidence three(c);
  (void)two.compute(f[0], f[1], lateral_motion(true));
  (void)three.compute(f[0], f[1], lateral_motion(true));
  const MotionEvidence& a = two.compute(f[1], f[2], lateral_motion(true));
  const double two_frame = mean_in(a, now);
  const MotionEvidence& b = three.compute(f[1], f[2], lateral_motion(true));
  std::printf("along the line: two-frame %.3f, three-frame %.3f\n", two_frame, mean_in(b, now));
  EXPECT_NE(b.model.find("three-frame"), std::string::npos) << b.model;
  EXPECT_LT(two_frame, 0.1);
  EXPECT_GT(mean_in(b, now), 0.5);
  cv::Mat bg_mask(kSize, CV_8U, cv::Scalar(255));
  bg_mask(cv::Rect(kAlong.x - 10, kAlong.y - 10, kAlong.width + 30, kAlong.height + 20)).setTo(0);
  EXPECT_LT(cv::mean(b.diff, bg_mask & b.valid)[0], 0.05);
  // After reset() there is no last pair: the two-frame tests only.
  three.reset();
  EXPECT_EQ(three.compute(f[1], f[2], lateral_motion(true)).model.find("three-frame"), std::string::npos);
  // A patch that keeps its implied depth (3 m, twice) is a static point to all three frames.
  const auto g = along_line_frames(3.0, 3.0);
  EpipolarEvidence steady(c);
  (void)steady.compute(g[0], g[1], lateral_motion(true));
  EXPECT_LT(mean_in(steady.compute(g[1], g[2], lateral_motion(true)), kAlong + cv::Point(10, 0)), 0.1);
}

// --- The longer temporal baseline ---

namespace {

const cv::Rect kSlow(140, 90, 40, 40);
constexpr double kWalkerShift = 0.5, kWalkerRise = 0.45;  // pixels per frame

/// The background's shift per frame of a camera moving 0.1 m sideways, per row: a surface
/// whose depth varies with the row (7.5-37.5 m for f = 150: 0.4-2 px), so that the pair's
/// essential matrix is well posed (a single plane is not).
double row_shift(double y) { return 1.0 + 0.6 * std::sin(2.0 * CV_PI * y / 70.0); }

/// Frames 0..n-1 of that camera: the background at row y shifted n x row_shift(y), and a
/// patch at constant depth (kWalkerShift a frame along its horizontal epipolar line) that also
/// rises kWalkerRise a frame: off the line by less than the flow's noise (flow_noise 0.5 px)
/// in any two consecutive frames.
std::vector<Frame> slow_walker_frames(int n) {
  const cv::Mat bg = texture();
  cv::Mat obj(kSize, CV_8U);
  cv::RNG rng(17);
  rng.fill(obj, cv::RNG::UNIFORM, 0, 256);
  cv::GaussianBlur(obj, obj, {7, 7}, 1.5);
  cv::Mat map_x(kSize, CV_32F), map_y(kSize, CV_32F);
  std::vector<Frame> out;
  for (int k = 0; k < n; ++k) {
    for (int y = 0; y < kSize.height; ++y)
      for (int x = 0; x < kSize.width; ++x) {
        map_x.at<float>(y, x) = static_cast<float>(x - k * row_shift(y));
        map_y.at<float>(y, x) = static_cast<float>(y);
      }
    cv::Mat f;
    cv::remap(bg, f, map_x, map_y, cv::INTER_CUBIC, cv::BORDER_REFLECT);
    const cv::Mat o = shifted(obj, k * kWalkerShift, -k * kWalkerRise);
    const cv::Rect to = kSlow + cv::Point(cvRound(k * kWalkerShift), -cvRound(k * kWalkerRise));
    o(to).copyTo(f(to));
    out.push_back(make_frame(f, k));
  }
  return out;
}

/// What a perfect estimator hands on for each consecutive pair: the metric lateral motion and
/// a grid of background matches.
EgoMotion slow_walker_motion() {
  EgoMotion e = lateral_motion(true);
  for (int y = 8; y < kSize.height - 8; y += 8)
    for (int x = 8; x < kSize.width - 8; x += 8) {
      if (cv::Rect(kSlow.x - 8, kSlow.y - 16, kSlow.width + 16, kSlow.height + 24).contains({x, y})) continue;
      e.points_prev.emplace_back(static_cast<float>(x), static_cast<float>(y));
      e.epipolar.points_cur.emplace_back(static_cast<float>(x + row_shift(y)), static_cast<float>(y));
      e.foreground.push_back(0);
    }
  return e;
}

/// The evidence of the last pair of `f` run through one EpipolarEvidence from the start.
const MotionEvidence& run_through(EpipolarEvidence& e, const std::vector<Frame>& f) {
  const EgoMotion ego = slow_walker_motion();
  for (std::size_t i = 1; i + 1 < f.size(); ++i) (void)e.compute(f[i - 1], f[i], ego);
  return e.compute(f[f.size() - 2], f.back(), ego);
}

}  // namespace

TEST(EpipolarEvidence, LongerBaselineSeesAWalkerSlowerThanTheFlowNoise) {
  // 0.45 px a frame off its epipolar line: below flow_noise (0.5 px) in any consecutive pair;
  // over eight frames 3.6 px, against the chain's noise of sqrt(8) x 0.5 px + 0.15 x its
  // 5.6 px flow.
  const std::vector<Frame> f = slow_walker_frames(9);
  const cv::Rect now = kSlow + cv::Point(cvRound(8 * kWalkerShift), -cvRound(8 * kWalkerRise));
  EpipolarEvidenceConfig c;
  c.ground_bound = false;  // the corrugated surface is no ground for a walker to stand on
  EpipolarEvidence two(c);
  const MotionEvidence& a = run_through(two, f);
  const double two_frame = mean_in(a, now);
  cv::Mat bg_mask(kSize, CV_8U, cv::Scalar(255));
  bg_mask(cv::Rect(kSlow.x - 10, kSlow.y - 20, kSlow.width + 25, kSlow.height + 30)).setTo(0);
  const double two_bg = cv::mean(a.diff, bg_mask & a.valid)[0];
  EXPECT_EQ(a.model.find(" over "), std::string::npos) << a.model;
  c.baseline_frames = 8;
  EpipolarEvidence eight(c);
  const MotionEvidence& b = run_through(eight, f);
  std::printf("slow walker: two-frame %.3f (background %.3f), eight-frame %.3f (background %.3f), %s\n", two_frame,
              two_bg, mean_in(b, now), cv::mean(b.diff, bg_mask & b.valid)[0], b.model.c_str());
  EXPECT_NE(b.model.find("over 8 frames"), std::string::npos) << b.model;
  EXPECT_LT(two_frame, 0.05);
  EXPECT_GT(mean_in(b, now), 0.3);
  EXPECT_LT(cv::mean(b.diff, bg_mask & b.valid)[0], 0.05);  // the static world stays explained
}

TEST(EpipolarEvidence, BaselineStopsWhereTheBackgroundWouldMoveTooFarAndAfterReset) {
  const std::vector<Frame> f = slow_walker_frames(9);
  EpipolarEvidenceConfig c;
  c.baseline_frames = 6;
  c.baseline_max_shift = 2.5;  // the background's median shift is 1 px a frame: two frames
  EpipolarEvidence e(c);
  EXPECT_NE(run_through(e, f).model.find("over 2 frames"), std::string::npos);
  // After reset() the ring holds no earlier frame: consecutive frames only.
  e.reset();
  EXPECT_EQ(e.compute(f[7], f[8], slow_walker_motion()).model.find(" over "), std::string::npos);
  // A rotating camera (no translation to measure) stays on the rotation-only fallback.
  EpipolarEvidence r(c);
  const EgoMotion rot = lateral_motion(true, true);
  for (std::size_t i = 1; i + 1 < f.size(); ++i) (void)r.compute(f[i - 1], f[i], rot);
  const MotionEvidence& last = r.compute(f[7], f[8], rot);
  EXPECT_NE(last.model.find("rotation-only"), std::string::npos) << last.model;
}

namespace {

/// The pair's true geometry and background matches of a generated scene (frames k-1, k of
/// `s`, 0-based), as a perfect epipolar estimator would hand them on: R, t (metric), K, F,
/// and a grid of static pixels with their exact matches.
EgoMotion true_motion(const Scene3dSequence& s, std::size_t k) {
  EgoMotion e;
  e.ok = true;
  e.estimator = "truth";
  auto& g = e.epipolar;
  const CameraPose &a = s.poses[k - 1], &b = s.poses[k];
  g.ok = g.calibrated = g.metric = true;
  g.K = s.K;
  g.R_cur_prev = b.R_world_cam.t() * a.R_world_cam;
  g.t_cur_prev = b.R_world_cam.t() * (a.centre - b.centre);
  const cv::Vec3d& t = g.t_cur_prev;
  const cv::Matx33d tx(0, -t[2], t[1], t[2], 0, -t[0], -t[1], t[0], 0);
  const cv::Matx33d K_inv = s.K.inv();
  g.F_cur_prev = K_inv.t() * tx * g.R_cur_prev * K_inv;
  const cv::Size size = s.frames[k].size();
  for (int y = 6; y < size.height - 6; y += 8)
    for (int x = 6; x < size.width - 6; x += 8) {
      const auto q = static_motion(s, s.frames[k].index, cv::Point2d(x, y));
      if (!q || q->x < 0 || q->y < 0 || q->x >= size.width || q->y >= size.height) continue;
      e.points_prev.emplace_back(static_cast<float>(x), static_cast<float>(y));
      g.points_cur.emplace_back(static_cast<float>(q->x), static_cast<float>(q->y));
      e.foreground.push_back(0);
    }
  std::vector<cv::Point2f> pp(e.points_prev.begin(), e.points_prev.end());
  const cv::Mat H = pp.size() >= 8 ? cv::findHomography(pp, g.points_cur, cv::LMEDS) : cv::Mat();
  e.warp.model = WarpModelKind::Homography;
  if (!H.empty()) e.warp.H_cur_prev = cv::Matx33d(H);
  return e;
}

// The street scenes of docs/parallax/score.sh (320x240, 20 frames), for the report tests.
Scene3dConfig score_street(CameraPath path, unsigned seed) {
  Scene3dConfig c;
  c.layout = SceneLayout::Street;
  c.path = path;
  c.size = {320, 240};
  c.frames = 20;
  c.speed = 0.1;
  c.yaw_amplitude_deg = 8.0;
  c.yaw_rate_deg = 1.0;
  c.objects = 4;
  c.seed = seed;
  return c;
}

}  // namespace

// A measurement, not a check (docs/parallax.md, "Three-frame depth test"): on the street
// scenes of docs/parallax/score.sh (seeds 1-6, forward, turning, lateral, 320x240, 20 frames)
// with the true camera motion and background matches (so the estimator's errors do not
// count), the walkers' pixels and walker-frames that the evidence lights (>= 0.5) with the
// two-frame tests, only with the three-frame test, or with neither. A walker-frame is lit when
// more than half of its valid mask pixels are. Run with --gtest_also_run_disabled_tests.
TEST(EpipolarReport, DISABLED_WhatOnlyTheThreeFrameTestSees) {
  std::printf("path seed | walker px: two-frame / three-frame only / neither | walker-frames: two / three only / "
              "neither / all | background px lit: two / with three\n");
  for (const CameraPath path : {CameraPath::Forward, CameraPath::Turning, CameraPath::Lateral}) {
    for (unsigned seed = 1; seed <= 6; ++seed) {
      const Scene3dSequence s = generate_scene3d(score_street(path, seed));
      EpipolarEvidenceConfig ec;
      EpipolarEvidence two(ec);
      ec.three_frame = true;
      EpipolarEvidence three(ec);
      long px2 = 0, px3 = 0, px0 = 0, bg = 0, bg2 = 0, bg3 = 0;
      int w2 = 0, w3 = 0, w0 = 0, wall = 0;
      for (std::size_t k = 1; k < s.frames.size(); ++k) {
        const EgoMotion e = true_motion(s, k);
        const cv::Mat a = two.compute(s.frames[k - 1], s.frames[k], e).diff.clone();
        const MotionEvidence& b = three.compute(s.frames[k - 1], s.frames[k], e);
        if (k < 2) continue;  // no three frames yet
        cv::Mat near;
        cv::dilate(s.masks[k], near, cv::Mat(), {-1, -1}, 2);
        std::map<int, std::array<int, 3>> per;  // label: valid, lit two, lit with three
        for (int y = 0; y < a.rows; ++y)
          for (int x = 0; x < a.cols; ++x) {
            if (!b.valid.at<uchar>(y, x)) continue;
            const bool l2 = a.at<float>(y, x) >= 0.5f, l3 = b.diff.at<float>(y, x) >= 0.5f;
            const int id = s.labels[k].at<uchar>(y, x);
            if (id == 0) {
              if (near.at<uchar>(y, x)) continue;
              ++bg, bg2 += l2, bg3 += l3;
              continue;
            }
            auto& v = per[id];
            ++v[0], v[1] += l2, v[2] += l3;
            if (l2) ++px2;
            else if (l3) ++px3;
            else ++px0;
          }
        for (const BoxRecord& r : s.ground_truth) {
          if (r.frame != s.frames[k].index || r.confidence <= 0) continue;
          const auto it = per.find(r.id);
          if (it == per.end() || it->second[0] < 20) continue;
          const auto& v = it->second;
          ++wall;
          if (2 * v[1] > v[0]) ++w2;
          else if (2 * v[2] > v[0]) ++w3;
          else ++w0;
        }
      }
      const double n = static_cast<double>(std::max(1L, px2 + px3 + px0)), nb = static_cast<double>(std::max(1L, bg));
      std::printf("%s %u | %.3f / %.3f / %.3f | %d / %d / %d / %d | %.4f / %.4f\n",
                  std::string(to_string(path)).c_str(), seed, px2 / n, px3 / n, px0 / n, w2, w3, w0, wall, bg2 / nb,
                  bg3 / nb);
    }
  }
}

// A measurement, not a check (docs/parallax.md, "Automatic choice", session 7): the
// homography residual the automatic choice thresholds (EpipolarGeometry::homography_residual,
// smoothed 0.7 / 0.3 as evidence.kind auto does), per frame, from the epipolar estimator (the
// default ego config with kind epipolar; K for the street scenes, none for the rest, as
// docs/parallax/auto.sh runs them) on planar or rotating footage (the generated 2-D sequences
// of docs/tracking.md at 320x240, seeds 11-16; the real clips of ../shared/data at 427x240 /
// 320x180, when present) and on the street scenes of docs/parallax/score.sh (seeds 1-6).
// Run with --gtest_also_run_disabled_tests.
TEST(EpipolarReport, DISABLED_HomographyResidualOnPlanarAndStreetFootage) {
  EstimatorConfig ec;
  ec.kind = EstimatorKind::Epipolar;
  auto report = [&](const std::string& name, const std::vector<Frame>& frames, std::optional<cv::Matx33d> K) {
    auto est = make_epipolar_estimator(ec, K);
    std::vector<double> raw, smooth;
    double s = -1;
    for (std::size_t k = 1; k < frames.size(); ++k) {
      const EgoMotion e = est->estimate(frames[k - 1], frames[k]);
      if (!e.ok || !e.epipolar.ok) continue;
      const double r = e.epipolar.pure_rotation ? 0.0 : e.epipolar.homography_residual;
      s = s < 0 ? r : 0.7 * s + 0.3 * r;
      raw.push_back(r), smooth.push_back(s);
    }
    auto q = [](std::vector<double> v, double p) {
      if (v.empty()) return 0.0;
      std::sort(v.begin(), v.end());
      return v[static_cast<std::size_t>(p * static_cast<double>(v.size() - 1) + 0.5)];
    };
    std::printf("%s: %zu frames, residual median %.3f p90 %.3f max %.3f; smoothed median %.3f p10 %.3f max %.3f\n",
                name.c_str(), raw.size(), q(raw, 0.5), q(raw, 0.9), q(raw, 1.0), q(smooth, 0.5), q(smooth, 0.1),
                q(smooth, 1.0));
  };
  for (const CameraMotion cam : {CameraMotion::Mixed, CameraMotion::Shake}) {
    for (unsigned seed = 11; seed <= 16; ++seed) {
      SynthConfig c;
      c.camera = cam;
      c.size = {320, 240};
      c.objects = 3;
      c.seed = seed;
      c.frames = 60;
      report(std::string(to_string(cam)) + "-320x240-" + std::to_string(seed), generate_synthetic(c).frames, std::nullopt);
    }
  }
  const std::filesystem::path data = egotrack::test::shared_data_dir();
  for (const std::string clip : {"davis/car-shadow", "davis/drift-straight", "davis/scooter-black", "davis/dance-twirl",
                                 "fbms-bear02"}) {
    const bool davis = clip.rfind("davis", 0) == 0;
    const auto dir = data / clip / (davis ? "JPEGImages" : "");
    if (data.empty() || !std::filesystem::exists(dir)) continue;
    FrameSequenceOptions o;
    o.resize = davis ? cv::Size(427, 240) : cv::Size(320, 180);
    FrameSequence seq(dir, o);
    std::vector<Frame> frames;
    while (auto f = seq.next()) frames.push_back(*f);
    report(clip, frames, std::nullopt);
  }
  for (const CameraPath path : {CameraPath::Forward, CameraPath::Turning, CameraPath::Lateral}) {
    for (unsigned seed = 1; seed <= 6; ++seed) {
      const Scene3dSequence s = generate_scene3d(score_street(path, seed));
      report("street " + std::string(to_string(path)) + " " + std::to_string(seed), s.frames, s.K);
    }
  }
}
