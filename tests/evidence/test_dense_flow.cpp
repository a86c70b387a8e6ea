#include <cmath>
#include <limits>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include "egotrack/core/error.hpp"
#include "egotrack/evidence/dense_flow.hpp"
#include "evidence_fixture.hpp"

namespace egotrack {
namespace {

cv::Mat texture(cv::Size size, unsigned seed) { return test::smooth_texture(size, seed, 2.0, 0, 255); }

cv::Mat shifted(const cv::Mat& img, double dx, double dy) {
  cv::Mat out;
  const cv::Matx23d m(1, 0, dx, 0, 1, dy);
  cv::warpAffine(img, out, m, img.size(), cv::INTER_LINEAR, cv::BORDER_REFLECT);
  return out;
}

TEST(DenseFlow, RecoversAShiftAndIsConsistentBothWays) {
  const cv::Mat a = texture({160, 120}, 3);
  const cv::Mat b = shifted(a, 2.0, -1.0);
  DenseFlow flow(DisPreset::Fast);
  const cv::Mat& f = flow.compute(a, b, true);
  ASSERT_EQ(f.type(), CV_32FC2);
  const cv::Rect inner(20, 20, 120, 80);
  const cv::Scalar mean = cv::mean(f(inner));
  EXPECT_NEAR(mean[0], 2.0, 0.2);
  EXPECT_NEAR(mean[1], -1.0, 0.2);
  cv::Mat err;
  forward_backward_error(flow.forward(), flow.backward(), err);
  EXPECT_LT(cv::mean(err(inner))[0], 0.3);
  // The same buffers again (no fresh field): the second call gives the same flow.
  const cv::Mat first = f.clone();
  flow.compute(a, b, false);
  EXPECT_TRUE(flow.backward().empty());
  EXPECT_EQ(cv::norm(first, flow.forward(), cv::NORM_INF), 0.0);
}

TEST(DenseFlow, WiderPatchStrideIsAppliedAndStillRecoversAShift) {
  const cv::Mat a = texture({160, 120}, 3);
  const cv::Mat b = shifted(a, 2.0, -1.0);
  DenseFlow preset(DisPreset::Medium), wide(DisPreset::Medium, -1, 4);
  const cv::Mat f3 = preset.compute(a, b, false).clone();
  const cv::Mat& f4 = wide.compute(a, b, false);
  // Other patches, another field: the stride reached DIS.
  EXPECT_GT(cv::norm(f3, f4, cv::NORM_INF), 0.0);
  const cv::Scalar mean = cv::mean(f4(cv::Rect(20, 20, 120, 80)));
  EXPECT_NEAR(mean[0], 2.0, 0.2);
  EXPECT_NEAR(mean[1], -1.0, 0.2);
}

TEST(DenseFlow, ForwardBackwardErrorFlagsInconsistentFlowAndLeavingPixels) {
  cv::Mat f(10, 10, CV_32FC2, cv::Scalar(1, 0)), b(10, 10, CV_32FC2, cv::Scalar(-1, 0));
  cv::Mat err;
  forward_backward_error(f, b, err);
  EXPECT_FLOAT_EQ(err.at<float>(5, 5), 0.0f);
  EXPECT_TRUE(std::isinf(err.at<float>(5, 9)));  // 9 + 1 leaves the image
  b.setTo(cv::Scalar(1, 0));
  forward_backward_error(f, b, err);
  EXPECT_FLOAT_EQ(err.at<float>(5, 5), 2.0f);
}

TEST(DenseFlow, TextureAndMagnitudeQuantile) {
  cv::Mat flat(40, 40, CV_8U, cv::Scalar(100)), tex, scratch;
  patch_texture(flat, 5, tex, scratch);
  EXPECT_FLOAT_EQ(static_cast<float>(cv::norm(tex, cv::NORM_INF)), 0.0f);
  const cv::Mat rich = texture({40, 40}, 5);
  patch_texture(rich, 5, tex, scratch);
  EXPECT_GT(cv::mean(tex)[0], 1.0);

  cv::Mat f(10, 10, CV_32FC2, cv::Scalar(0.3, 0.4));  // |f| = 0.5
  f(cv::Rect(0, 0, 10, 2)).setTo(cv::Scalar(3, 4));   // 20 % at 5
  EXPECT_NEAR(flow_magnitude_quantile(f, {}, 0.5), 0.5, 0.02);
  EXPECT_NEAR(flow_magnitude_quantile(f, {}, 0.9), 5.0, 0.02);
  cv::Mat mask(10, 10, CV_8U, cv::Scalar(0));
  EXPECT_EQ(flow_magnitude_quantile(f, mask, 0.5), 0.0);
  mask(cv::Rect(0, 0, 10, 2)).setTo(255);
  EXPECT_NEAR(flow_magnitude_quantile(f, mask, 0.5), 5.0, 0.02);
}

TEST(DenseFlow, WeakestGradientIsZeroOnAnEdgeAndTheGradientOnATexture) {
  // A ramp 2x + 3y has one gradient direction: patch_texture sees sqrt(13) grey levels per
  // pixel, the weakest direction none (flow along its level lines is not measured).
  cv::Mat ramp(40, 40, CV_8U);
  for (int y = 0; y < 40; ++y)
    for (int x = 0; x < 40; ++x) ramp.at<uchar>(y, x) = static_cast<uchar>(2 * x + 3 * y);
  cv::Mat g, scratch, t, t_scratch;
  weakest_gradient(ramp, 8, g, scratch);
  patch_texture(ramp, 8, t, t_scratch);
  EXPECT_NEAR(g.at<float>(20, 20), 0.0f, 1e-3f);
  EXPECT_NEAR(t.at<float>(20, 20), std::sqrt(13.0f), 1e-3f);
  // A checkerboard of 4 px squares varies both ways: the weakest direction carries as much
  // gradient as the strongest.
  cv::Mat board(40, 40, CV_8U);
  for (int y = 0; y < 40; ++y)
    for (int x = 0; x < 40; ++x) board.at<uchar>(y, x) = ((x / 4 + y / 4) % 2) ? 200 : 50;
  weakest_gradient(board, 8, g, scratch);
  EXPECT_GT(g.at<float>(20, 20), 20.0f);
  // Flat: nothing.
  weakest_gradient(cv::Mat(40, 40, CV_8U, cv::Scalar(90)), 8, g, scratch);
  EXPECT_FLOAT_EQ(g.at<float>(20, 20), 0.0f);
}

TEST(DenseFlow, RejectsImagesOfOtherTypesOrSizes) {
  DenseFlow flow;
  const cv::Mat a(20, 20, CV_8U, cv::Scalar(0)), b(20, 21, CV_8U, cv::Scalar(0)), c(20, 20, CV_32F, cv::Scalar(0));
  EXPECT_THROW(flow.compute(a, b, false), InputError);
  EXPECT_THROW(flow.compute(a, c, false), InputError);
}

}  // namespace
}  // namespace egotrack
