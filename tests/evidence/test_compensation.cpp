// The compensation stage: the difference image I_d (seed 001 Eq. 6) with its mask, noise
// floor and gradient suppression, checked bit for bit against the same computation in plain
// OpenCV passes (absdiff, mask, threshold, convertTo, integer Sobel), borders included.
#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>

#include "egotrack/evidence/compensation.hpp"
#include "egotrack/core/error.hpp"
#include "evidence_fixture.hpp"

using namespace egotrack;
using egotrack::test::shift;

namespace {

Frame random_frame(cv::Size size, int index, unsigned seed) {
  Frame f;
  f.index = index;
  f.gray.create(size, CV_8U);
  cv::RNG rng(seed);
  rng.fill(f.gray, cv::RNG::UNIFORM, 0, 256);
  cv::GaussianBlur(f.gray, f.gray, {5, 5}, 1.5);  // texture with edges of every strength
  cv::cvtColor(f.gray, f.color, cv::COLOR_GRAY2BGR);
  return f;
}

// I_d as separate OpenCV passes, from the stage's own warped frame and mask.
cv::Mat reference_diff(const cv::Mat& blurred_cur, const MotionEvidence& ev, const CompensationConfig& c) {
  cv::Mat d8, out;
  cv::absdiff(blurred_cur, ev.warped_prev, d8);
  cv::bitwise_and(d8, ev.valid, d8);
  if (c.noise_floor > 0.0) cv::threshold(d8, d8, c.noise_floor * 255.0, 0, cv::THRESH_TOZERO);
  d8.convertTo(out, CV_32F, 1.0 / 255.0);
  if (c.gradient_suppression > 0.0) {
    cv::Mat gx, gy;
    cv::Sobel(ev.warped_prev, gx, CV_16S, 1, 0, 3);
    cv::Sobel(ev.warped_prev, gy, CV_16S, 0, 1, 3);
    const auto g0 = static_cast<float>(c.gradient_suppression);
    for (int y = 0; y < out.rows; ++y) {
      for (int x = 0; x < out.cols; ++x) {
        const float fx = gx.at<short>(y, x), fy = gy.at<short>(y, x);
        out.at<float>(y, x) *= g0 / (g0 + 0.125f * std::sqrt(fx * fx + fy * fy));
      }
    }
  }
  return out;
}

cv::Mat blurred(const Frame& f, const CompensationConfig& c) {
  cv::Mat out;
  cv::GaussianBlur(f.gray, out, {c.blur, c.blur}, 0.0, 0.0, cv::BORDER_REPLICATE);
  return out;
}

}  // namespace

TEST(Compensation, DifferenceEqualsThePlainOpenCvPassesBitForBit) {
  // Sizes that leave SIMD tails and one-pixel borders; margin 0 keeps the frame's border valid.
  for (const cv::Size size : {cv::Size(320, 240), cv::Size(77, 53), cv::Size(18, 3)}) {
    for (const double g0 : {0.0, 20.0}) {
      for (const int margin : {0, 4}) {
        for (const double floor : {0.0, 0.04}) {
          CompensationConfig c;
          c.gradient_suppression = g0;
          c.margin = margin;
          c.noise_floor = floor;
          Compensator comp(c);
          const Frame prev = random_frame(size, 1, 7), cur = random_frame(size, 2, 8);
          const MotionEvidence& ev = comp.compute(prev, cur, shift(1.5, -0.75));
          ASSERT_EQ(ev.diff.type(), CV_32F);
          ASSERT_EQ(ev.diff.size(), size);
          const cv::Mat want = reference_diff(blurred(cur, c), ev, c);
          EXPECT_EQ(cv::norm(ev.diff, want, cv::NORM_INF), 0.0)
              << size << " g0 " << g0 << " margin " << margin << " floor " << floor;
          cv::Mat integral;
          cv::integral(ev.diff, integral, CV_64F);
          EXPECT_EQ(cv::norm(ev.integral, integral, cv::NORM_INF), 0.0);
          // The uncompensated difference, for the panels.
          cv::Mat raw8, raw;
          cv::absdiff(blurred(cur, c), blurred(prev, c), raw8);
          raw8.convertTo(raw, CV_32F, 1.0 / 255.0);
          EXPECT_EQ(cv::norm(ev.raw_diff, raw, cv::NORM_INF), 0.0);
        }
      }
    }
  }
}

TEST(Compensation, IdenticalFramesGiveNoDifferenceAndTheMaskZeroesTheRest) {
  CompensationConfig c;
  Compensator comp(c);
  const Frame a = random_frame({160, 120}, 1, 3);
  Frame b = a;
  b.index = 2;
  b.gray = a.gray.clone();
  EXPECT_EQ(cv::countNonZero(comp.compute(a, b, shift(0, 0)).diff), 0);
  // A shift leaves a band the previous frame did not see: invalid there, and 0 in I_d.
  const MotionEvidence& ev = comp.compute(a, random_frame({160, 120}, 3, 4), shift(6, 0));
  EXPECT_TRUE(ev.trusted);
  for (int y = 0; y < ev.diff.rows; ++y) {
    for (int x = 0; x < 6 + c.margin; ++x) {
      ASSERT_EQ(ev.valid.at<uchar>(y, x), 0) << x << "," << y;
      ASSERT_EQ(ev.diff.at<float>(y, x), 0.0f) << x << "," << y;
    }
  }
  EXPECT_GT(cv::countNonZero(ev.diff), ev.diff.total() / 4);
}

TEST(Compensation, FailedEgoMotionIsUntrustedAndBadFramesThrow) {
  Compensator comp(CompensationConfig{});
  const Frame a = random_frame({64, 48}, 1, 1), b = random_frame({64, 48}, 2, 2);
  EgoMotion failed;
  failed.ok = false;
  EXPECT_FALSE(comp.compute(a, b, failed).trusted);
  EXPECT_THROW((void)comp.compute(a, random_frame({32, 48}, 3, 3), shift(0, 0)), InputError);
  EXPECT_THROW((void)comp.compute(Frame{}, b, shift(0, 0)), InputError);
}
