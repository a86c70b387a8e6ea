// Seed 002's stereo path: calibration files, SGBM disparity against ground truth, Eq. 7 and
// the visual odometry against the camera poses, residual-flow evidence on object masks.
#include <algorithm>
#include <cmath>
#include <map>
#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include "egotrack/core/error.hpp"
#include "egotrack/stereo/residual_flow.hpp"
#include "egotrack/synthetic/scene3d.hpp"
#include "egotrack/stereo/disparity.hpp"
#include "egotrack/io/calibration.hpp"
#include "egotrack/io/ground_truth.hpp"
#include "egotrack/stereo/odometry.hpp"
#include "egotrack/stereo/pipeline.hpp"
#include "test_support.hpp"

namespace egotrack {
namespace {

namespace fs = std::filesystem;

Scene3dConfig stereo_scene(CameraPath path, int frames = 6) {
  Scene3dConfig c;
  c.frames = frames;
  c.size = cv::Size(320, 240);
  c.path = path;
  c.stereo = true;
  c.stereo_baseline = 0.3;
  c.seed = 3;
  return c;
}

/// One scene per path, rendered once for the whole file.
const Scene3dSequence& scene(CameraPath path) {
  static std::map<CameraPath, Scene3dSequence> cache;
  auto it = cache.find(path);
  if (it == cache.end()) it = cache.emplace(path, generate_scene3d(stereo_scene(path))).first;
  return it->second;
}


/// The true flow current -> previous of the static scene (from the true depth and poses).
cv::Mat true_backward_flow(const Scene3dSequence& seq, int frame, const StereoCalib& calib, cv::Mat& valid) {
  const StereoMotion truth = motion_between(seq.poses[static_cast<std::size_t>(frame - 2)],
                                            seq.poses[static_cast<std::size_t>(frame - 1)]);
  cv::Mat flow;
  predict_ego_flow(truth, calib, stereo_disparity(seq, frame), flow, valid);
  return flow;
}

/// Eq. 7's input from the true flow and depth of the static scene, on a grid of `step` px.
std::vector<FlowPoint> true_flow_points(const Scene3dSequence& seq, int frame, const StereoCalib& calib, int step) {
  cv::Mat valid;
  const cv::Mat flow = true_backward_flow(seq, frame, calib, valid);
  const cv::Mat gt = stereo_disparity(seq, frame);
  std::vector<FlowPoint> pts;
  for (int y = 10; y < flow.rows - 10; y += step) {
    for (int x = 10; x < flow.cols - 10; x += step) {
      if (!valid.at<uchar>(y, x)) continue;
      const cv::Vec2f f = flow.at<cv::Vec2f>(y, x);
      pts.push_back({cv::Point2d(x, y), cv::Point2d(x + f[0], y + f[1]), calib.depth(gt.at<float>(y, x))});
    }
  }
  return pts;
}

/// The (V, W) of a solve_eq7 result.
template <class Params>
StereoMotion motion_of(const Params& m) {
  StereoMotion est;
  est.V = cv::Vec3d(m[0], m[1], m[2]);
  est.W = cv::Vec3d(m[3], m[4], m[5]);
  return est;
}

TEST(StereoCalib, RoundTripsThroughTheFile) {
  const auto dir = test::scratch("stereo_calib");
  StereoCalib c;
  c.K = cv::Matx33d(500, 0, 160, 0, 510, 120, 0, 0, 1);
  c.baseline = 0.54;
  c.image_size = cv::Size(320, 240);
  write_stereo_calib(c, dir / "calib.yaml");
  const StereoCalib r = read_stereo_calib(dir / "calib.yaml");
  EXPECT_EQ(r.K, c.K);
  EXPECT_DOUBLE_EQ(r.baseline, 0.54);
  EXPECT_EQ(r.image_size, c.image_size);
  EXPECT_NEAR(r.depth(r.disparity(7.5)), 7.5, 1e-12);
  // XML and JSON go through FileStorage, YAML through yaml-cpp: all three read back the same.
  for (const char* name : {"calib.xml", "calib.json"}) {
    write_stereo_calib(c, dir / name);
    const StereoCalib o = read_stereo_calib(dir / name);
    EXPECT_EQ(o.K, c.K) << name;
    EXPECT_DOUBLE_EQ(o.baseline, 0.54) << name;
    EXPECT_EQ(o.image_size, c.image_size) << name;
  }
}

TEST(StereoCalib, BadFilesAreInputErrorsNamingTheFile) {
  const auto dir = test::scratch("stereo_calib_bad");
  auto expect_error = [](const fs::path& p, const std::string& needle) {
    try {
      (void)read_stereo_calib(p);
      FAIL() << "no error for " << p;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(p.string()), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
    }
  };
  expect_error(dir / "missing.yaml", "cannot open");
  std::ofstream(dir / "garbage.yaml") << "%YAML:1.0\n---\nK: [1, 2\n";
  expect_error(dir / "garbage.yaml", "parse");
  std::ofstream(dir / "nobaseline.yaml") << "%YAML:1.0\n---\nK: !!opencv-matrix\n  rows: 3\n  cols: 3\n  dt: d\n"
                                            "  data: [500, 0, 160, 0, 500, 120, 0, 0, 1]\n";
  expect_error(dir / "nobaseline.yaml", "baseline");
  std::ofstream(dir / "negative.yaml") << "%YAML:1.0\n---\nK: !!opencv-matrix\n  rows: 3\n  cols: 3\n  dt: d\n"
                                          "  data: [500, 0, 160, 0, 500, 120, 0, 0, 1]\nbaseline: -0.1\n";
  expect_error(dir / "negative.yaml", "baseline must be positive");
}

TEST(Disparity, PngRoundTripKeepsQuarterPixelsAndInvalid) {
  const auto dir = test::scratch("stereo_disparity_png");
  cv::Mat d(4, 5, CV_32F, cv::Scalar(0));
  d.at<float>(1, 2) = 12.34f;
  d.at<float>(3, 4) = 0.5f;
  write_disparity_png(d, dir / "d.png");
  const cv::Mat r = read_disparity_png(dir / "d.png");
  ASSERT_EQ(r.size(), d.size());
  EXPECT_NEAR(r.at<float>(1, 2), 12.34f, 1.0 / 512);
  EXPECT_NEAR(r.at<float>(3, 4), 0.5f, 1.0 / 512);
  EXPECT_EQ(r.at<float>(0, 0), 0.0f);
}

TEST(Disparity, SgbmIsCloseToTheTruthOnAGeneratedPair) {
  const auto& seq = scene(CameraPath::Forward);
  DisparityEstimator sgbm;
  const cv::Mat gt = stereo_disparity(seq, 1);
  ASSERT_FALSE(gt.empty());
  const cv::Mat& d = sgbm.compute(seq.frames[0].gray, seq.right[0].gray);
  const DisparityError e = disparity_error(d, gt);
  std::printf("SGBM vs truth (320x240, baseline 0.3 m): mean abs %.3f px, bad>1px %.1f%%, density %.1f%%\n", e.mean_abs,
              100 * e.bad1, 100 * e.density);
  EXPECT_LT(e.mean_abs, 0.6);
  EXPECT_LT(e.bad1, 0.10);
  EXPECT_GT(e.density, 0.6);
}

TEST(Disparity, MismatchedPairIsAnInputError) {
  DisparityEstimator sgbm;
  cv::Mat a(240, 320, CV_8U, cv::Scalar(0)), b(240, 300, CV_8U, cv::Scalar(0));
  EXPECT_THROW(sgbm.compute(a, b), InputError);
}

TEST(Eq7, RecoversTheTrueMotionFromTrueFlowAndDepth) {
  const auto& seq = scene(CameraPath::Turning);
  const StereoCalib calib = stereo_calib(seq);
  const int frame = 3;
  const std::vector<FlowPoint> pts = true_flow_points(seq, frame, calib, 20);
  ASSERT_GT(pts.size(), 50u);
  const StereoMotion truth = motion_between(seq.poses[frame - 2], seq.poses[frame - 1]);
  const auto m = solve_eq7(pts, calib.K, true);
  ASSERT_TRUE(m);
  const StereoMotion est = motion_of(*m);
  const MotionError e = motion_error(est, truth);
  EXPECT_LT(e.translation, 0.01) << est.V << " vs " << truth.V;
  EXPECT_LT(e.rotation, 0.01) << est.W << " vs " << truth.W;
}

TEST(Eq7, InstantaneousModelIsBiasedUnderForwardMotion) {
  // The literal Eq. 7 ignores the change of depth over the frame: with 0.4 m per frame at a few
  // metres that is several per cent, which the discrete form removes (what vo_discrete is for).
  const auto& seq = scene(CameraPath::Forward);
  const StereoCalib calib = stereo_calib(seq);
  const int frame = 3;
  const std::vector<FlowPoint> pts = true_flow_points(seq, frame, calib, 10);
  const StereoMotion truth = motion_between(seq.poses[frame - 2], seq.poses[frame - 1]);
  auto error_of = [&](bool discrete) {
    const auto m = solve_eq7(pts, calib.K, discrete);
    EXPECT_TRUE(m);
    return motion_error(motion_of(*m), truth).translation;
  };
  const double discrete = error_of(true), instantaneous = error_of(false);
  std::printf("Eq. 7 on true flow, forward: |dV|/|V| discrete %.4f, instantaneous %.4f\n", discrete, instantaneous);
  EXPECT_LT(discrete, 0.005);
  EXPECT_GT(instantaneous, 2 * discrete);
}

TEST(Eq7, TooFewOrDegeneratePointsGiveNothing) {
  const cv::Matx33d K(300, 0, 160, 0, 300, 120, 0, 0, 1);
  std::vector<FlowPoint> two{{{10, 10}, {11, 10}, 5.0}, {{100, 50}, {101, 50}, 5.0}};
  EXPECT_FALSE(solve_eq7(two, K, true));
  std::vector<FlowPoint> same(10, FlowPoint{{50, 50}, {51, 50}, 5.0});
  EXPECT_FALSE(solve_eq7(same, K, true));
}

/// Evidence summed on and off the objects' mask, where the residual was measured.
struct EvidenceSums {
  double on = 0, off = 0;
  long long n_on = 0, n_off = 0;
  void add(const StereoResult& r, const cv::Mat& mask) {
    for (int y = 0; y < mask.rows; ++y) {
      for (int x = 0; x < mask.cols; ++x) {
        if (!r.measured.at<uchar>(y, x)) continue;
        const float e = r.evidence->diff.at<float>(y, x);
        if (mask.at<uchar>(y, x)) {
          on += e, ++n_on;
        } else {
          off += e, ++n_off;
        }
      }
    }
  }
};

/// Runs the stereo stages over a scene; returns the per-frame results' summaries.
struct PathScores {
  std::vector<double> translation, ego_flow;
  double evidence_objects = 0, evidence_background = 0;
  int ok = 0, steps = 0;
};

PathScores run_path(CameraPath path) {
  const auto& seq = scene(path);
  const StereoCalib calib = stereo_calib(seq);
  StereoPipeline pipeline(StereoConfig{}, calib);
  PathScores out;
  EvidenceSums sums;
  cv::Mat gt_flow, gt_valid, est_flow, est_valid;
  for (std::size_t i = 0; i < seq.frames.size(); ++i) {
    const StereoResult& r = pipeline.process(seq.frames[i], seq.right[i]);
    if (r.first) continue;
    ++out.steps;
    if (!r.motion.ok) continue;
    ++out.ok;
    const StereoMotion truth = motion_between(seq.poses[i - 1], seq.poses[i]);
    out.translation.push_back(motion_error(r.motion, truth).translation);
    const cv::Mat gt = stereo_disparity(seq, static_cast<int>(i + 1));
    predict_ego_flow(truth, calib, gt, gt_flow, gt_valid);
    predict_ego_flow(r.motion, calib, gt, est_flow, est_valid);
    double num = 0, den = 0;
    for (int y = 0; y < gt.rows; ++y) {
      for (int x = 0; x < gt.cols; ++x) {
        if (!gt_valid.at<uchar>(y, x) || !est_valid.at<uchar>(y, x)) continue;
        num += cv::norm(est_flow.at<cv::Vec2f>(y, x) - gt_flow.at<cv::Vec2f>(y, x));
        den += cv::norm(gt_flow.at<cv::Vec2f>(y, x));
      }
    }
    out.ego_flow.push_back(num / den);
    sums.add(r, seq.masks[i]);
  }
  const double so = sums.on, sb = sums.off;
  const long long no = sums.n_on, nb = sums.n_off;
  out.evidence_objects = no ? so / static_cast<double>(no) : 0.0;
  out.evidence_background = nb ? sb / static_cast<double>(nb) : 0.0;
  return out;
}

double median_of(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 1e9 : v[v.size() / 2];
}

TEST(StereoOdometry, ForwardSceneWithinFourPercentOfTheTruth) {
  // Seed 002's figure: within 4 % of the INS; here of the renderer's camera poses, measured as
  // |V - V_true| / |V_true| and as the ego flow's error relative to the true ego flow.
  const PathScores s = run_path(CameraPath::Forward);
  std::printf("forward: %d/%d ok, median |dV|/|V| %.4f, median ego-flow error %.4f\n", s.ok, s.steps,
              median_of(s.translation), median_of(s.ego_flow));
  EXPECT_EQ(s.ok, s.steps);
  EXPECT_LT(median_of(s.translation), 0.04);
  EXPECT_LT(median_of(s.ego_flow), 0.04);
  // No frame locks onto a moving object (without ground-seeded RANSAC two frames of this
  // scene did: errors above 100 %).
  EXPECT_LT(*std::max_element(s.translation.begin(), s.translation.end()), 0.10);
}

TEST(StereoOdometry, TurningSceneWithinFourPercentOfTheTruth) {
  const PathScores s = run_path(CameraPath::Turning);
  std::printf("turning: %d/%d ok, median |dV|/|V| %.4f, median ego-flow error %.4f\n", s.ok, s.steps,
              median_of(s.translation), median_of(s.ego_flow));
  EXPECT_EQ(s.ok, s.steps);
  EXPECT_LT(median_of(s.translation), 0.04);
  EXPECT_LT(median_of(s.ego_flow), 0.04);
}

TEST(StereoOdometry, CarriedOverPyramidGivesWhatAFreshOdometryGives) {
  // estimate_tracked keeps the current frame's Lucas-Kanade pyramid for the next call. In
  // sequence (prev = the last call's frame) and out of sequence (prev = another frame: the
  // kept pyramid must not be used) it must agree exactly with an odometry that starts fresh.
  const auto& seq = scene(CameraPath::Forward);
  const StereoCalib calib = stereo_calib(seq);
  DisparityEstimator sgbm{StereoConfig{}};
  std::vector<cv::Mat> disparity;
  for (std::size_t i = 0; i < 4; ++i) disparity.push_back(sgbm.compute(seq.frames[i].gray, seq.right[i].gray).clone());
  StereoOdometry kept(StereoConfig{}, calib);
  const auto pairs = std::vector<std::pair<int, int>>{{1, 0}, {2, 1}, {3, 1}, {2, 0}};  // (cur, prev)
  for (const auto& [c, p] : pairs) {
    // The tracked points, not the motion: the RANSAC's random stream differs between the two.
    (void)kept.estimate_tracked(seq.frames[c].gray, disparity[c], seq.frames[p].gray);
    StereoOdometry fresh(StereoConfig{}, calib);
    (void)fresh.estimate_tracked(seq.frames[c].gray, disparity[c], seq.frames[p].gray);
    const auto &a = kept.points(), &b = fresh.points();
    ASSERT_GT(b.size(), 50u) << c << " " << p;
    ASSERT_EQ(a.size(), b.size()) << c << " " << p;
    for (std::size_t k = 0; k < a.size(); ++k) {
      ASSERT_EQ(a[k].cur, b[k].cur) << c << " " << p << " point " << k;
      ASSERT_EQ(a[k].prev, b[k].prev) << c << " " << p << " point " << k;
    }
  }
}

TEST(ResidualFlow, EvidenceIsHigherOnMovingObjectsThanOnTheBackground) {
  const PathScores s = run_path(CameraPath::Forward);
  std::printf("evidence: objects %.3f, background %.4f\n", s.evidence_objects, s.evidence_background);
  EXPECT_GT(s.evidence_objects, 0.5);
  EXPECT_GT(s.evidence_objects, 5 * s.evidence_background);
}

TEST(ResidualFlow, EvidenceInvariants) {
  const auto& seq = scene(CameraPath::Lateral);
  StereoPipeline pipeline(StereoConfig{}, stereo_calib(seq));
  (void)pipeline.process(seq.frames[0], seq.right[0]);
  const StereoResult& r = pipeline.process(seq.frames[1], seq.right[1]);
  ASSERT_NE(r.evidence, nullptr);
  const MotionEvidence& ev = *r.evidence;
  EXPECT_EQ(ev.frame, seq.frames[1].index);
  EXPECT_TRUE(ev.trusted);
  double lo = 0, hi = 0;
  cv::minMaxLoc(ev.diff, &lo, &hi);
  EXPECT_GE(lo, 0.0);
  EXPECT_LE(hi, 1.0);
  EXPECT_EQ(cv::countNonZero((ev.diff > 0) & (ev.valid == 0)), 0) << "evidence outside the valid region";
  EXPECT_EQ(cv::countNonZero((ev.diff > 0) & (r.measured == 0)), 0) << "evidence where nothing was measured";
  EXPECT_EQ(cv::countNonZero((r.measured > 0) & (r.disparity <= 0)), 0) << "measured without disparity";
  EXPECT_EQ(cv::countNonZero((r.measured > 0) & (ev.valid == 0)), 0) << "measured but not seen";
  // valid is what the previous frame saw (MotionEvidence's contract), not where depth is:
  // pixels without a disparity inside the frame stay valid with evidence 0.
  EXPECT_GT(cv::countNonZero((ev.valid > 0) & (r.disparity <= 0)), 0) << "valid tied to the disparity";
  ASSERT_EQ(ev.integral.size(), cv::Size(ev.diff.cols + 1, ev.diff.rows + 1));
  EXPECT_NEAR(ev.window_mean(0, 0, ev.diff.cols, ev.diff.rows), cv::mean(ev.diff)[0], 1e-6);
  EXPECT_TRUE(r.ego.ok);
  EXPECT_EQ(r.ego.estimator, "stereo");
}

TEST(Segmentation, OtsuFindsABlobAndDropsSpeckle) {
  cv::Mat residual(120, 160, CV_32F, cv::Scalar(0.5)), valid(120, 160, CV_8U, cv::Scalar(255));
  residual(cv::Rect(40, 30, 25, 35)).setTo(9.0);
  residual.at<float>(100, 140) = 20.0f;  // one hot pixel: below seg_min_area
  StereoConfig c;
  const auto boxes = segment_residual(residual, valid, c);
  ASSERT_EQ(boxes.size(), 1u);
  EXPECT_EQ(boxes[0], cv::Rect2d(40, 30, 25, 35));
  // Nothing above the floor: no boxes.
  EXPECT_TRUE(segment_residual(cv::Mat(120, 160, CV_32F, cv::Scalar(1.0)), valid, c).empty());
}

TEST(StereoPipeline, BadInputsAreInputErrors) {
  const auto& seq = scene(CameraPath::Forward);
  StereoCalib calib = stereo_calib(seq);
  StereoPipeline pipeline(StereoConfig{}, calib);
  Frame small = seq.right[0];
  cv::resize(small.gray, small.gray, cv::Size(300, 200));
  cv::resize(small.color, small.color, cv::Size(300, 200));
  small.source = "right/frame_000001.png";
  try {
    (void)pipeline.process(seq.frames[0], small);
    FAIL() << "no error for a right frame of another size";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("right/frame_000001.png"), std::string::npos) << e.what();
  }
  EXPECT_THROW((void)pipeline.process(seq.frames[0], cv::Mat(10, 10, CV_32F, cv::Scalar(0))), InputError);
  EXPECT_THROW((void)pipeline.process(seq.frames[0], Frame{}), InputError);
  calib.image_size = cv::Size(640, 480);
  StereoPipeline wrong_calib(StereoConfig{}, calib);
  EXPECT_THROW((void)wrong_calib.process(seq.frames[0], seq.right[0]), InputError);
  StereoConfig bad;
  bad.block_size = 4;
  EXPECT_THROW(StereoPipeline(bad, stereo_calib(seq)), ConfigError);
}

TEST(ResidualFlow, PhotometricGateDarkensTheFlowHaloNotTheObjects) {
  // Dense flow spreads an object's motion over the background beside it; where the ego-warped
  // previous frame already matches the current one, that residual is halo. The gate must take
  // background evidence away and leave most of the objects' evidence.
  const auto& seq = scene(CameraPath::Forward);
  auto run = [&](double gate, double& objects, double& background) {
    StereoConfig config;
    config.photometric_gate = gate;
    StereoPipeline pipeline(config, stereo_calib(seq));
    EvidenceSums sums;
    for (std::size_t i = 0; i < 4; ++i) {
      const StereoResult& r = pipeline.process(seq.frames[i], seq.right[i]);
      if (r.evidence) sums.add(r, seq.masks[i]);
    }
    ASSERT_GT(sums.n_on, 0);
    ASSERT_GT(sums.n_off, 0);
    objects = sums.on / static_cast<double>(sums.n_on), background = sums.off / static_cast<double>(sums.n_off);
  };
  double o0 = 0, b0 = 0, o1 = 0, b1 = 0;
  run(0.0, o0, b0);
  run(12.0, o1, b1);
  std::printf("gate 0: objects %.3f background %.4f; gate 12: objects %.3f background %.4f\n", o0, b0, o1, b1);
  EXPECT_LT(b1, b0);
  EXPECT_GT(o1, 0.8 * o0);
}

}  // namespace
}  // namespace egotrack
