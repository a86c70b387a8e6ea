// Properties every particle model must have, as a typed suite over the models the library
// ships (add a model to `Models` and it is held to the same): states ride the ego-motion in
// its direction, weights are positive and higher on evidence, bins tell states apart,
// spawned states sit where the filter put them, and the filter over the model gathers on a
// moving blob. A model is built from a ParticleFilterConfig, as the filter's factory builds it.
#include <gtest/gtest.h>

#include <cmath>

#include <opencv2/imgproc.hpp>

#include "egotrack/tracking/particle_filter.hpp"
#include "egotrack/tracking/particle_model.hpp"

using namespace egotrack;

namespace {

// Evidence that is 1 on a disc and 0 elsewhere, with its integral image.
MotionEvidence disc_evidence(cv::Size size, cv::Point centre, int radius, int frame = 2) {
  MotionEvidence ev;
  ev.frame = frame;
  ev.trusted = true;
  ev.diff = cv::Mat::zeros(size, CV_32F);
  cv::circle(ev.diff, centre, radius, cv::Scalar(1.0), cv::FILLED);
  ev.valid = cv::Mat(size, CV_8U, cv::Scalar(255));
  cv::integral(ev.diff, ev.integral, CV_64F);
  return ev;
}

EgoMotion shift(double dx, double dy) {
  EgoMotion e;
  e.ok = true;
  e.warp = Warp::identity(WarpModelKind::Affine);
  e.warp.params[2] = dx;
  e.warp.params[5] = dy;
  e.warp.H_cur_prev = cv::Matx33d(1, 0, dx, 0, 1, dy, 0, 0, 1);
  return e;
}

ParticleFilterConfig noiseless() {
  ParticleFilterConfig c;
  c.position_noise = 0.0;
  c.velocity_noise = 0.0;
  return c;
}

}  // namespace

template <class Model>
class ParticleModelProperties : public ::testing::Test {};

using Models = ::testing::Types<PositionVelocityModel>;
TYPED_TEST_SUITE(ParticleModelProperties, Models);

TYPED_TEST(ParticleModelProperties, StatesRideTheEgoMotionInItsDirection) {
  static_assert(ParticleModel<TypeParam>);
  const TypeParam model(noiseless());
  Rng rng(3);
  auto s = model.spawn_at({100.0f, 80.0f}, rng);
  auto still = s;
  model.predict(still, EgoMotion{}, rng);  // no ego-motion: own motion only
  model.predict(s, shift(7, -5), rng);
  const cv::Point2f moved = TypeParam::position(s) - TypeParam::position(still);
  EXPECT_NEAR(moved.x, 7.0f, 1e-3);
  EXPECT_NEAR(moved.y, -5.0f, 1e-3);
}

TYPED_TEST(ParticleModelProperties, WeightsArePositiveAndHigherOnEvidence) {
  const TypeParam model(ParticleFilterConfig{});
  const MotionEvidence ev = disc_evidence({160, 120}, {80, 60}, 12);
  Rng rng(5);
  const float on = model.likelihood(model.spawn_at({80.0f, 60.0f}, rng), ev);
  const float off = model.likelihood(model.spawn_at({20.0f, 20.0f}, rng), ev);
  const float outside = model.likelihood(model.spawn_at({-50.0f, 500.0f}, rng), ev);
  for (const float w : {on, off, outside}) {
    EXPECT_TRUE(std::isfinite(w));
    EXPECT_GT(w, 0.0f);
  }
  EXPECT_GT(on, 10 * off);
}

TYPED_TEST(ParticleModelProperties, BinsTellApartWhatIsFarAndJoinWhatIsEqual) {
  const TypeParam model(noiseless());
  Rng rng(7);
  const auto a = model.spawn_at({40.0f, 40.0f}, rng);
  auto b = a;
  EXPECT_EQ(model.bin(a), model.bin(b));
  model.predict(b, shift(50, 0), rng);
  EXPECT_NE(model.bin(a), model.bin(b));
}

TYPED_TEST(ParticleModelProperties, SpawnedStatesSitWhereTheFilterPutsThem) {
  const TypeParam model(ParticleFilterConfig{});
  Rng rng(11);
  for (const cv::Point2f p : {cv::Point2f(0, 0), cv::Point2f(12.5f, 99.25f), cv::Point2f(319, 239)}) {
    const cv::Point2f q = TypeParam::position(model.spawn_at(p, rng));
    EXPECT_EQ(q, p);
  }
}

TYPED_TEST(ParticleModelProperties, TheFilterGathersOnAMovingBlob) {
  ParticleFilterConfig c;
  c.seed = 17;
  AdaptiveParticleFilter<TypeParam> filter(TypeParam(c), c);
  const cv::Size size(160, 120);
  cv::Point centre(50, 60);
  for (int frame = 2; frame < 12; ++frame) {
    centre.x += 3;  // the blob moves right, the camera stands still
    filter.step(shift(0, 0), disc_evidence(size, centre, 10, frame));
  }
  double mass_near = 0.0;
  for (std::size_t i = 0; i < filter.size(); ++i) {
    const cv::Point2f p = TypeParam::position(filter.states()[i]);
    if (std::hypot(p.x - centre.x, p.y - centre.y) < 15) mass_near += filter.weights()[i];
  }
  EXPECT_GT(mass_near, 0.6) << "weight within 15 px of the blob";
}

// Spawn hints (the Tracker sets them at a step from the clusters' measured shifts): a fresh
// particle inside a hint's box starts with the hint's velocity (spread velocity_noise), one
// outside with the stationary spread around 0; both draw the same two numbers.
TEST(PositionVelocityModel, FreshParticlesInsideAHintStartWithItsVelocity) {
  ParticleFilterConfig c;
  PositionVelocityModel model(c);
  const SpawnHint hint{cv::Rect2f(50, 50, 40, 30), cv::Point2f(12, -6)};
  model.set_spawn_hints(std::span<const SpawnHint>(&hint, 1));
  Rng a(17), b(17);
  double in_x = 0, in_y = 0, out_x = 0, out_y = 0;
  const int n = 400;
  for (int i = 0; i < n; ++i) {
    const auto in = model.spawn_at({70.0f, 60.0f}, a);
    const auto out = model.spawn_at({10.0f, 10.0f}, b);
    in_x += in.vx, in_y += in.vy, out_x += out.vx, out_y += out.vy;
  }
  EXPECT_NEAR(in_x / n, 12.0, 0.3);
  EXPECT_NEAR(in_y / n, -6.0, 0.3);
  EXPECT_NEAR(out_x / n, 0.0, 0.4);
  EXPECT_NEAR(out_y / n, 0.0, 0.4);
  EXPECT_EQ(a.uniform_double(), b.uniform_double()) << "the same draws in and outside a hint";
  model.set_spawn_hints({});
  Rng d(17);
  EXPECT_NEAR(model.spawn_at({70.0f, 60.0f}, d).vx, PositionVelocityModel(c).spawn_at({70.0f, 60.0f}, b = Rng(17)).vx, 1e-6)
      << "no hints: the stationary spread";
}
