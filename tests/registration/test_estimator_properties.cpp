// Properties every ego-motion estimator must have, stamped over every EstimatorKind of
// EnumNames<EstimatorKind> (so a new estimator is tested as soon as it has a name): the right
// warp direction on a known shift, the identity on a still pair, a failure as a value on a
// blank frame, and the name it reports.
#include <gtest/gtest.h>

#include <string>

#include <fmt/format.h>

#include "egotrack/core/warp.hpp"
#include "egotrack/registration/estimator.hpp"
#include "registration_images.hpp"

using namespace egotrack;

namespace {

class EstimatorProperties : public ::testing::TestWithParam<EstimatorKind> {
 protected:
  [[nodiscard]] std::unique_ptr<EgoMotionEstimator> make() const {
    EstimatorConfig c;
    c.kind = GetParam();
    return make_estimator(c);
  }
};

std::vector<EstimatorKind> every_estimator() {
  std::vector<EstimatorKind> out;
  for (const auto& [kind, name] : EnumNames<EstimatorKind>::names) out.push_back(kind);
  return out;
}

Warp translation(double dx, double dy) {
  Warp w = Warp::identity(WarpModelKind::Affine);
  w.params[2] = dx;
  w.params[5] = dy;
  w.H_cur_prev = cv::Matx33d(1, 0, dx, 0, 1, dy, 0, 0, 1);
  return w;
}

}  // namespace

TEST_P(EstimatorProperties, AKnownShiftIsRecoveredInItsDirection) {
  const cv::Size size(320, 240);
  const auto [prev, cur] = test::shifted_pair(size, 6, -4);
  const EgoMotion m = make()->estimate(prev, cur);
  ASSERT_TRUE(m.ok) << m.message;
  EXPECT_LT(mean_grid_error(m.warp, translation(6, -4), size), 0.5);
  // Wrong direction would be 2 * |(6, -4)| = 14 px off.
  EXPECT_GT(mean_grid_error(m.warp, translation(-6, 4), size), 10.0);
}

TEST_P(EstimatorProperties, AStillPairGivesTheIdentity) {
  const auto [prev, cur] = test::shifted_pair({320, 240}, 0, 0);
  const EgoMotion m = make()->estimate(prev, cur);
  ASSERT_TRUE(m.ok) << m.message;
  EXPECT_LT(mean_grid_error(m.warp, Warp::identity(m.warp.model), {320, 240}), 0.2);
}

TEST_P(EstimatorProperties, ABlankFrameIsAFailureNotAnException) {
  const Frame blank = test::make_frame(cv::Mat(240, 320, CV_8UC1, cv::Scalar(90)), 1);
  Frame blank2 = blank;
  blank2.index = 2;
  EgoMotion m;
  ASSERT_NO_THROW(m = make()->estimate(blank, blank2));
  EXPECT_FALSE(m.ok);
  EXPECT_FALSE(m.message.empty());
}

TEST_P(EstimatorProperties, UnrelatedNoiseFramesAreNotOk) {
  // Independent pure noise in every frame: no warp relates them, so no estimate may be ok
  // (issue 18: an exact fit of the model's minimal sample, rms 1e-14, was reported ok;
  // Fourier-Mellin's peaks reached min_peak by chance: now they must stand out of the noise).
  cv::RNG rng(18);
  auto noise = [&rng](int index) {
    cv::Mat m(120, 160, CV_8UC1);
    rng.fill(m, cv::RNG::UNIFORM, 0, 256);
    return test::make_frame(m, index);
  };
  auto estimator = make();
  Frame prev = noise(1);
  int ok = 0;
  std::string last;
  for (int i = 2; i <= 20; ++i) {
    Frame cur = noise(i);
    const EgoMotion m = estimator->estimate(prev, cur);
    if (m.ok) ++ok, last += fmt::format("frame {}: {} inliers of {}, rms {}; ", i, m.inliers, m.matches, m.rms);
    prev = std::move(cur);
  }
  EXPECT_EQ(ok, 0) << "of 19 noise pairs; last ok " << last;
}

TEST_P(EstimatorProperties, ReportsItsConfigurationName) {
  EXPECT_EQ(make()->name(), to_string(GetParam()));
  EXPECT_EQ(make()->estimate(test::make_frame(test::random_texture({160, 120}), 1),
                             test::make_frame(test::random_texture({160, 120}), 2))
                .estimator,
            to_string(GetParam()));
}

INSTANTIATE_TEST_SUITE_P(EveryEstimator, EstimatorProperties, ::testing::ValuesIn(every_estimator()),
                         [](const auto& info) {
                           std::string name(to_string(info.param));
                           for (char& ch : name) {
                             if (ch == '-') ch = '_';
                           }
                           return name;
                         });
