// Seed 002's stereo path: calibration files, SGBM disparity against ground truth, Eq. 7 and
// the visual odometry against the camera poses, residual-flow evidence on object masks.
#include <cmath>
#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include "egotrack/error.hpp"
#include "egotrack/residual_flow.hpp"
#include "egotrack/scene3d.hpp"
#include "egotrack/stereo.hpp"
#include "egotrack/stereo_odometry.hpp"
#include "egotrack/stereo_pipeline.hpp"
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

StereoCalib calib_of(const Scene3dSequence& seq) {
  StereoCalib c;
  c.K = seq.K;
  c.baseline = seq.stereo_baseline;
  c.image_size = seq.frames.front().size();
  return c;
}

/// The true flow current -> previous of the static scene (from the true depth and poses).
cv::Mat true_backward_flow(const Scene3dSequence& seq, int frame, const StereoCalib& calib, cv::Mat& valid) {
  const StereoMotion truth = motion_between(seq.poses[static_cast<std::size_t>(frame - 2)],
                                            seq.poses[static_cast<std::size_t>(frame - 1)]);
  cv::Mat flow;
  predict_ego_flow(truth, calib, stereo_disparity(seq, frame), flow, valid);
  return flow;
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
  const StereoCalib calib = calib_of(seq);
  const int frame = 3;
  cv::Mat valid;
  const cv::Mat flow = true_backward_flow(seq, frame, calib, valid);
  const cv::Mat gt = stereo_disparity(seq, frame);
  std::vector<FlowPoint> pts;
  for (int y = 10; y < 230; y += 20) {
    for (int x = 10; x < 310; x += 20) {
      if (!valid.at<uchar>(y, x)) continue;
      const cv::Vec2f f = flow.at<cv::Vec2f>(y, x);
      pts.push_back({cv::Point2d(x, y), cv::Point2d(x + f[0], y + f[1]), calib.depth(gt.at<float>(y, x))});
    }
  }
  ASSERT_GT(pts.size(), 50u);
  const StereoMotion truth = motion_between(seq.poses[frame - 2], seq.poses[frame - 1]);
  const auto m = solve_eq7(pts, calib.K, true);
  ASSERT_TRUE(m);
  StereoMotion est;
  est.V = cv::Vec3d((*m)[0], (*m)[1], (*m)[2]);
  est.W = cv::Vec3d((*m)[3], (*m)[4], (*m)[5]);
  const MotionError e = motion_error(est, truth);
  EXPECT_LT(e.translation, 0.01) << est.V << " vs " << truth.V;
  EXPECT_LT(e.rotation, 0.01) << est.W << " vs " << truth.W;
}

}  // namespace
}  // namespace egotrack
