// The live IMU's pieces of the epipolar prior: gyroscope integration between frames and the
// translation's direction under a known rotation.
#include <cmath>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/core.hpp>

#include "egotrack/core/camera.hpp"
#include "egotrack/registration/epipolar.hpp"
#include "egotrack/registration/imu_prior.hpp"

using namespace egotrack;

namespace {

// Frobenius distance of two rotations: exact to rounding (an angle through acos loses half the digits near 0).
double distance_between(const cv::Matx33d& a, const cv::Matx33d& b) { return cv::norm(a - b); }

// Readings at `rate` Hz of a constant angular velocity from t0 to t1.
void feed(GyroIntegrator& g, cv::Vec3d omega, double t0, double t1, double rate = 200.0) {
  for (double t = t0; t <= t1 + 1e-9; t += 1.0 / rate) ASSERT_TRUE(g.add({t, omega}));
}

}  // namespace

TEST(GyroIntegrator, ConstantRateGivesTheInverseBodyRotation) {
  GyroIntegrator g;
  const cv::Vec3d omega(0.0, 0.5, 0.1);  // rad/s, camera axes (identity extrinsics)
  feed(g, omega, 0.0, 0.2);
  EXPECT_FALSE(g.rotation_to(0.05));  // the first frame: no interval yet
  const auto R = g.rotation_to(0.15);
  ASSERT_TRUE(R);
  // The body turned by exp(omega * 0.1); points turn the other way.
  EXPECT_LT(distance_between(*R, rotation_from_vector(-omega * 0.1)), 1e-9);
}

TEST(GyroIntegrator, ExtrinsicsCarryTheRotationIntoCameraAxes) {
  // IMU axes as ROS bodies have them (x forward, y left, z up) to the optical frame (x right,
  // y down, z forward): X_cam = R_ci X_imu.
  const cv::Matx33d R_ci(0, -1, 0, 0, 0, -1, 1, 0, 0);
  GyroIntegrator g(R_ci);
  feed(g, cv::Vec3d(0, 0, 0.4), 0.0, 0.3);  // yaw left about the body's z (up)
  (void)g.rotation_to(0.0);
  const auto R = g.rotation_to(0.25);
  ASSERT_TRUE(R);
  // Up is the camera's -y: the camera turned by +0.1 rad about -y, points by -0.1 rad about it.
  EXPECT_LT(distance_between(*R, rotation_from_vector(cv::Vec3d(0, 0.1, 0))), 1e-9);
}

TEST(GyroIntegrator, RatesChangingInsideTheIntervalAreIntegratedPiecewise) {
  GyroIntegrator g;
  ASSERT_TRUE(g.add({0.00, {0, 0, 1.0}}));
  ASSERT_TRUE(g.add({0.05, {0, 0, 3.0}}));
  (void)g.rotation_to(0.0);
  const auto R = g.rotation_to(0.1);  // 0.05 s at 1 rad/s, then 0.05 s at 3 rad/s: 0.2 rad
  ASSERT_TRUE(R);
  EXPECT_LT(distance_between(*R, rotation_from_vector(cv::Vec3d(0, 0, -0.2))), 1e-9);
}

TEST(GyroIntegrator, UncoveredIntervalsGiveNoPrior) {
  GyroIntegrator g;
  feed(g, cv::Vec3d(0, 0.2, 0), 0.0, 0.1);
  (void)g.rotation_to(0.1);
  EXPECT_FALSE(g.rotation_to(0.5));  // the IMU went silent for 0.4 s
  feed(g, cv::Vec3d(0, 0.2, 0), 0.65, 0.7);
  EXPECT_FALSE(g.rotation_to(0.7));  // no reading between 0.5 and 0.65 s (max_gap 0.1 s)
  EXPECT_TRUE(g.rotation_to(0.72));
  EXPECT_FALSE(g.rotation_to(0.72));  // time did not advance
  EXPECT_FALSE(g.add({0.1, {0, 0, 0}}));  // older than the last reading
}

TEST(GyroIntegrator, KeepsOnlyTheReadingsItStillNeeds) {
  GyroIntegrator g;
  for (int k = 0; k < 100; ++k) {
    feed(g, cv::Vec3d(0.1, 0, 0), k * 0.1, k * 0.1 + 0.095);
    (void)g.rotation_to(k * 0.1 + 0.1);
  }
  g.reset();
  EXPECT_FALSE(g.rotation_to(20.0));
}

TEST(TranslationGivenRotation, RecoversTheDirectionDespiteMovers) {
  const cv::Matx33d K(500, 0, 320, 0, 500, 240, 0, 0, 1);
  const cv::Matx33d R = rotation_from_vector(cv::Vec3d(0.01, -0.03, 0.005));
  const cv::Vec3d t = cv::normalize(cv::Vec3d(0.3, -0.05, 1.0));
  cv::RNG rng(3);
  std::vector<cv::Point2f> prev, cur;
  auto project = [&](const cv::Vec3d& X) {
    const cv::Vec3d x = K * X;
    return cv::Point2f(static_cast<float>(x[0] / x[2]), static_cast<float>(x[1] / x[2]));
  };
  for (int i = 0; i < 300; ++i) {
    const cv::Vec3d X(rng.uniform(-4.0, 4.0), rng.uniform(-3.0, 3.0), rng.uniform(4.0, 30.0));
    cv::Vec3d Xc = R * X + t * 0.4;
    if (i % 3 == 0) Xc += cv::Vec3d(rng.uniform(-0.5, 0.5), rng.uniform(-0.5, 0.5), 0);  // a third move
    prev.push_back(project(X));
    cur.push_back(project(Xc));
  }
  const auto found = translation_given_rotation(K, R, prev, cur, 1.0);
  ASSERT_TRUE(found);
  EXPECT_NEAR(std::abs(found->dot(t)), 1.0, 1e-4);
  EXPECT_NEAR(cv::norm(*found), 1.0, 1e-9);
  EXPECT_FALSE(translation_given_rotation(K, R, std::vector<cv::Point2f>{prev[0]}, std::vector<cv::Point2f>{cur[0]}, 1.0));
}
