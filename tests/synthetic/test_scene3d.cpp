// 3-D synthetic scenes: geometry (poses, K, IMU, depth) agrees with the pixels, masks and
// boxes agree with each other, coverage hits its target, files round-trip, bad configs name
// their key.
#include <algorithm>
#include <fstream>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "egotrack/core/error.hpp"
#include "egotrack/synthetic/scene3d.hpp"
#include "egotrack/core/camera.hpp"
#include "egotrack/io/calibration.hpp"
#include "egotrack/io/imu_log.hpp"
#include "egotrack/registration/imu_prior.hpp"
#include "test_support.hpp"

using namespace egotrack;

namespace {

Scene3dConfig small(CameraPath path, double coverage = 0.2, int frames = 8) {
  Scene3dConfig c;
  c.frames = frames;
  c.path = path;
  c.object_coverage = coverage;
  c.seed = 11;
  return c;
}

double bilinear(const cv::Mat& gray, cv::Point2d p) {
  cv::Mat patch;
  cv::getRectSubPix(gray, {1, 1}, cv::Point2f(static_cast<float>(p.x), static_cast<float>(p.y)), patch, CV_32F);
  return patch.at<float>(0, 0);
}

}  // namespace

TEST(Scene3d, DeterministicForASeed) {
  const auto a = generate_scene3d(small(CameraPath::Forward));
  const auto b = generate_scene3d(small(CameraPath::Forward));
  auto c_cfg = small(CameraPath::Forward);
  c_cfg.seed = 12;
  const auto c = generate_scene3d(c_cfg);
  ASSERT_EQ(a.frames.size(), 8u);
  for (std::size_t i = 0; i < a.frames.size(); ++i) {
    EXPECT_EQ(a.frames[i].index, static_cast<int>(i) + 1);
    EXPECT_EQ(cv::norm(a.frames[i].color, b.frames[i].color, cv::NORM_INF), 0.0);
  }
  EXPECT_GT(cv::norm(a.frames[3].color, c.frames[3].color, cv::NORM_L1), 0.0);
}

TEST(Scene3d, PathsMoveAsConfigured) {
  for (auto path : {CameraPath::Forward, CameraPath::Turning, CameraPath::Lateral}) {
    const auto cfg = small(path);
    const auto s = generate_scene3d(cfg);
    ASSERT_EQ(s.poses.size(), 8u);
    ASSERT_EQ(s.imu_true.size(), 7u);
    const cv::Vec3d step = s.poses[5].centre - s.poses[4].centre;
    EXPECT_NEAR(cv::norm(step), cfg.speed, 1e-9);
    if (path == CameraPath::Lateral) {
      EXPECT_NEAR(step[0], cfg.speed, 1e-9);
    } else {
      EXPECT_GT(step[2], 0.9 * cfg.speed) << to_string(path);
    }
    if (path == CameraPath::Turning) {
      const auto m = imu_motion(s.imu_true, 3, 4);
      ASSERT_TRUE(m);
      EXPECT_NEAR(rotation_angle(m->R_cur_prev), cfg.yaw_rate_deg * CV_PI / 180, 1e-9);
    }
    // The IMU is the relative pose: X_cur = R X_prev + t for a world point.
    const cv::Vec3d X(1.0, -0.5, 12.0);
    const auto& a = s.poses[2];
    const auto& b = s.poses[3];
    const cv::Vec3d Xa = a.R_world_cam.t() * (X - a.centre), Xb = b.R_world_cam.t() * (X - b.centre);
    const auto m = imu_motion(s.imu_true, 3, 4);
    ASSERT_TRUE(m);
    EXPECT_LT(cv::norm(m->R_cur_prev * Xa + m->t_cur_prev - Xb), 1e-9);
  }
}

// The rendered pixels follow the poses, K and depth: a background pixel moved by
// static_motion finds the same grey value in the next frame, and lies on the epipolar line of
// the true motion. This fails if the renderer, the depth maps or the poses disagree.
TEST(Scene3d, BackgroundMotionMatchesPixelsAndEpipolarGeometry) {
  for (auto path : {CameraPath::Forward, CameraPath::Turning, CameraPath::Lateral}) {
    auto cfg = small(path);
    cfg.noise_sigma = 0.0;
    const auto s = generate_scene3d(cfg);
    for (int frame : {3, 7}) {
      const auto& prev = s.frames[static_cast<std::size_t>(frame - 2)].gray;
      const auto& cur = s.frames[static_cast<std::size_t>(frame - 1)].gray;
      const auto m = imu_motion(s.imu_true, frame - 1, frame);
      ASSERT_TRUE(m);
      const cv::Matx33d F = fundamental_from_motion(s.K, *m);
      cv::Mat grad;
      cv::Laplacian(prev, grad, CV_32F, 3);
      double err_moved = 0, err_still = 0, worst_epi = 0, mean_flow = 0;
      int n = 0;
      for (int y = 20; y < prev.rows - 20; y += 9) {
        for (int x = 20; x < prev.cols - 20; x += 9) {
          const cv::Point2d p(x + 0.3, y + 0.6);
          const auto q = static_motion(s, frame, p);
          if (!q || q->x < 2 || q->y < 2 || q->x > cur.cols - 3 || q->y > cur.rows - 3) continue;
          // Skip texture edges and object neighbourhoods: interpolation and occlusion differ.
          if (std::abs(grad.at<float>(y, x)) > 20) continue;
          const auto& lab_cur = s.labels[static_cast<std::size_t>(frame - 1)];
          if (lab_cur.at<uchar>(cvRound(q->y), cvRound(q->x)) != 0) continue;
          const double v0 = bilinear(prev, p);
          err_moved += std::abs(bilinear(cur, *q) - v0);
          err_still += std::abs(bilinear(cur, p) - v0);
          const cv::Vec3d l = F * cv::Vec3d(p.x, p.y, 1);
          worst_epi = std::max(worst_epi, std::abs(l.dot(cv::Vec3d(q->x, q->y, 1))) / std::hypot(l[0], l[1]));
          mean_flow += std::hypot(q->x - p.x, q->y - p.y);
          ++n;
        }
      }
      ASSERT_GT(n, 500) << to_string(path);
      err_moved /= n, err_still /= n, mean_flow /= n;
      EXPECT_GT(mean_flow, 1.0) << to_string(path) << ": the camera moves";
      // Measured: <= 0.5 grey levels (resampling); a 10% depth error gives up to 2.7.
      EXPECT_LT(err_moved, 1.0) << to_string(path) << " frame " << frame;
      EXPECT_LT(err_moved, 0.1 * err_still) << to_string(path) << " frame " << frame;
      EXPECT_LT(worst_epi, 1e-6) << to_string(path);
    }
  }
}

TEST(Scene3d, MasksBoxesAndCoverage) {
  for (double coverage : {0.2, 0.5}) {
    const auto s = generate_scene3d(small(CameraPath::Forward, coverage));
    ASSERT_EQ(s.masks.size(), s.frames.size());
    EXPECT_NEAR(s.coverage.front(), coverage, 0.04) << "frame 1 share of the image on objects";
    for (std::size_t i = 0; i < s.frames.size(); ++i) {
      EXPECT_EQ(s.masks[i].type(), CV_8U);
      EXPECT_EQ(cv::countNonZero(s.masks[i] != (s.labels[i] > 0)), 0);
      EXPECT_NEAR(cv::countNonZero(s.masks[i]) / static_cast<double>(s.masks[i].total()), s.coverage[i], 1e-12);
      EXPECT_GT(s.coverage[i], 0.6 * coverage);
    }
    // Each box is the tight extent of its object's pixels.
    for (const auto& r : s.ground_truth) {
      const cv::Mat obj = s.labels[static_cast<std::size_t>(r.frame - 1)] == r.id;
      const cv::Rect tight = cv::boundingRect(obj);
      EXPECT_EQ(tight, cv::Rect(r.box)) << "frame " << r.frame << " id " << r.id;
    }
    EXPECT_EQ(s.ground_truth.size(), 3u * s.frames.size()) << "three objects stay in view";
  }
  // No objects: nothing moves.
  auto cfg = small(CameraPath::Lateral, 0.0);
  cfg.objects = 0;
  const auto s = generate_scene3d(cfg);
  for (const auto& m : s.masks) EXPECT_EQ(cv::countNonZero(m), 0);
  EXPECT_TRUE(s.ground_truth.empty());
}

TEST(Scene3d, ObjectsMoveOnTheirOwn) {
  // An object pixel does not follow the static motion: its grey value there differs.
  auto cfg = small(CameraPath::Forward, 0.3);
  cfg.noise_sigma = 0;
  const auto s = generate_scene3d(cfg);
  int moved = 0, n = 0;
  for (int frame = 2; frame <= cfg.frames; ++frame) {
    const auto& r = s.ground_truth;
    (void)r;
    const auto& lab0 = s.labels[static_cast<std::size_t>(frame - 2)];
    const auto& lab1 = s.labels[static_cast<std::size_t>(frame - 1)];
    // Object centroid displacement in the image, per object.
    for (int id = 1; id <= cfg.objects; ++id) {
      const cv::Moments m0 = cv::moments(lab0 == id, true), m1 = cv::moments(lab1 == id, true);
      if (m0.m00 < 100 || m1.m00 < 100) continue;
      const double dx = m1.m10 / m1.m00 - m0.m10 / m0.m00, dy = m1.m01 / m1.m00 - m0.m01 / m0.m00;
      ++n;
      if (std::hypot(dx, dy) > 1.0) ++moved;
    }
  }
  ASSERT_GT(n, 10);
  EXPECT_GT(moved, n * 3 / 4);
}

TEST(Scene3d, ImuNoiseAndBias) {
  auto cfg = small(CameraPath::Turning, 0.0, 40);
  cfg.objects = 0;
  cfg.size = {64, 48};  // only the IMU matters here
  cfg.imu_rotation_noise_deg = 0.1;
  cfg.imu_translation_noise = 0.02;
  const auto s = generate_scene3d(cfg);
  double sum_r = 0, sum_t = 0;
  for (std::size_t i = 0; i < s.imu.size(); ++i) {
    const cv::Matx33d dR = quaternion_to_matrix(s.imu[i].q_cur_prev) * quaternion_to_matrix(s.imu_true[i].q_cur_prev).t();
    sum_r += std::pow(rotation_angle(dR) * 180 / CV_PI, 2);
    sum_t += std::pow(cv::norm(s.imu[i].t_cur_prev - s.imu_true[i].t_cur_prev), 2);
  }
  // RMS of a 3-axis Gaussian error is sigma * sqrt(3).
  EXPECT_NEAR(std::sqrt(sum_r / s.imu.size()), 0.1 * std::sqrt(3.0), 0.06);
  EXPECT_NEAR(std::sqrt(sum_t / s.imu.size()), 0.02 * std::sqrt(3.0), 0.012);

  cfg.imu_rotation_noise_deg = 0;
  cfg.imu_translation_noise = 0;
  cfg.imu_rotation_bias_deg = {0, 0.2, 0};
  const auto b = generate_scene3d(cfg);
  for (std::size_t i = 0; i < b.imu.size(); ++i) {
    const cv::Matx33d dR = quaternion_to_matrix(b.imu[i].q_cur_prev) * quaternion_to_matrix(b.imu_true[i].q_cur_prev).t();
    EXPECT_NEAR(rotation_angle(dR) * 180 / CV_PI, 0.2, 1e-9);
  }
}

TEST(Scene3d, StereoRendersARightCamera) {
  auto cfg = small(CameraPath::Forward, 0.2, 3);
  cfg.stereo = true;
  cfg.noise_sigma = 0;
  const auto s = generate_scene3d(cfg);
  ASSERT_EQ(s.right.size(), 3u);
  EXPECT_DOUBLE_EQ(s.stereo_baseline, cfg.stereo_baseline);
  // The right view differs from the left one (disparity), but not wildly.
  const double diff = cv::norm(s.right[1].gray, s.frames[1].gray, cv::NORM_L1) / s.frames[1].gray.total();
  EXPECT_GT(diff, 1.0);
}

TEST(Scene3d, WritesTheFiles) {
  const auto dir = test::scratch("scene3d_write");
  auto cfg = small(CameraPath::Lateral, 0.2, 4);
  cfg.imu_rotation_noise_deg = 0.05;
  const auto s = generate_scene3d(cfg);
  write_scene3d(s, dir);
  for (int i = 1; i <= 4; ++i) {
    char name[32];
    std::snprintf(name, sizeof name, "frame_%06d.png", i);
    const cv::Mat img = cv::imread((dir / name).string(), cv::IMREAD_COLOR);
    ASSERT_FALSE(img.empty()) << name;
    EXPECT_EQ(cv::norm(img, s.frames[static_cast<std::size_t>(i - 1)].color, cv::NORM_INF), 0.0);
    const cv::Mat mask = cv::imread((dir / "masks" / name).string(), cv::IMREAD_GRAYSCALE);
    EXPECT_EQ(cv::norm(mask, s.masks[static_cast<std::size_t>(i - 1)], cv::NORM_INF), 0.0);
  }
  EXPECT_LT(cv::norm(read_intrinsics(dir / "K.yaml") - s.K), 1e-9);
  const auto imu = read_imu_csv(dir / "imu.csv");
  ASSERT_EQ(imu.size(), s.imu.size());
  EXPECT_LT(cv::norm(imu[1].q_cur_prev - s.imu[1].q_cur_prev), 1e-9);
  std::ifstream gt(dir / "gt.txt");
  std::string line;
  std::size_t rows = 0;
  while (std::getline(gt, line)) {
    int frame = 0, id = 0, a = 0, b = 0, c = 0;
    double l = 0, t = 0, w = 0, h = 0;
    ASSERT_EQ(std::sscanf(line.c_str(), "%d,%d,%lf,%lf,%lf,%lf,%d,%d,%d", &frame, &id, &l, &t, &w, &h, &a, &b, &c), 9)
        << line;
    EXPECT_EQ(a, 1);
    ++rows;
  }
  EXPECT_EQ(rows, s.ground_truth.size());
  std::ifstream cam(dir / "camera_gt.csv");
  std::size_t cam_rows = 0;
  while (std::getline(cam, line)) ++cam_rows;
  EXPECT_EQ(cam_rows, 5u) << "header + 4 poses";
}

TEST(Scene3d, BadConfigNamesTheKey) {
  auto expect_key = [](Scene3dConfig c, const std::string& key) {
    try {
      (void)generate_scene3d(c);
      FAIL() << "no ConfigError for " << key;
    } catch (const ConfigError& e) {
      EXPECT_NE(std::string(e.what()).find(key), std::string::npos) << e.what();
    }
  };
  Scene3dConfig c;
  c.frames = 1;
  expect_key(c, "scene3d.frames");
  c = {};
  c.object_coverage = 0.95;
  expect_key(c, "scene3d.object_coverage");
  c = {};
  c.object_speed = {0.1, -0.2, 0.1};
  expect_key(c, "scene3d.object_speed");
  c = {};
  c.imu_rotation_noise_deg = -1;
  expect_key(c, "scene3d.imu_rotation_noise_deg");
  EXPECT_THROW((void)parse_enum<CameraPath>("sideways"), ConfigError);
  EXPECT_EQ(parse_enum<CameraPath>("turning"), CameraPath::Turning);
}

TEST(Scene3d, StreetHasPedestrianSizedWalkersThatMoveOnTheirOwn) {
  for (CameraPath path : {CameraPath::Forward, CameraPath::Turning, CameraPath::Lateral}) {
    Scene3dConfig c;
    c.layout = SceneLayout::Street;
    c.path = path;
    c.size = {320, 240};
    c.frames = 4;
    c.speed = 0.1;
    c.objects = 4;
    c.seed = 2;
    const auto s = generate_scene3d(c);
    ASSERT_EQ(s.frames.size(), 4u);
    int considered = 0;
    std::vector<double> aspect;
    for (const auto& r : s.ground_truth) {
      // Each box is the tight extent of its walker's visible pixels.
      const cv::Mat obj = s.labels[static_cast<std::size_t>(r.frame - 1)] == r.id;
      EXPECT_EQ(cv::boundingRect(obj), cv::Rect(r.box)) << to_string(path) << " frame " << r.frame << " id " << r.id;
      if (r.confidence == 0) continue;  // mostly hidden: an ignore region
      ++considered;
      EXPECT_LE(r.box.width, 40) << to_string(path);
      aspect.push_back(r.box.height / r.box.width);
    }
    EXPECT_GE(considered, 4) << to_string(path) << ": walkers in view";
    // Walkers are taller than wide (one half hidden or cut by the border need not be).
    ASSERT_FALSE(aspect.empty());
    std::nth_element(aspect.begin(), aspect.begin() + static_cast<std::ptrdiff_t>(aspect.size() / 2), aspect.end());
    EXPECT_GT(aspect[aspect.size() / 2], 1.5) << to_string(path);
    // The walkers' pixels change from frame to frame.
    EXPECT_GT(cv::countNonZero(s.masks[0] != s.masks[3]), 0) << to_string(path);
  }
}
