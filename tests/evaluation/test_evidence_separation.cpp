// EvidenceSeparation: AUC, the background's percentiles and the share of object pixels above
// them, on evidence maps whose answer is known.
#include <gtest/gtest.h>

#include <vector>

#include <opencv2/core.hpp>

#include "egotrack/evaluation/evidence_separation.hpp"

namespace egotrack {
namespace {

MotionEvidence evidence_of(const cv::Mat& diff) {
  MotionEvidence e;
  e.diff = diff;
  e.valid = cv::Mat(diff.size(), CV_8U, cv::Scalar(255));
  return e;
}

TEST(EvidenceSeparation, PerfectEvidenceHasAucOneAndEveryObjectPixelAboveTheBackground) {
  cv::Mat mask = cv::Mat::zeros(60, 80, CV_8U);
  mask(cv::Rect(20, 20, 10, 10)).setTo(255);
  cv::Mat diff(60, 80, CV_32F);
  cv::randu(diff, 0.0, 0.3);          // background noise below 0.3
  diff.setTo(0.8, mask);              // objects well above it
  EvidenceSeparation s(2);
  const std::vector<cv::Rect2d> boxes{cv::Rect2d(20, 20, 10, 10)};
  s.add(evidence_of(diff), mask, boxes);
  const auto r = s.report();
  EXPECT_EQ(r.frames, 1);
  EXPECT_EQ(r.object_pixels, 100);
  // The 2 px band around the square is neither side.
  EXPECT_EQ(r.background_pixels, 60 * 80 - 14 * 14);
  EXPECT_NEAR(r.auc, 1.0, 1e-9);
  EXPECT_DOUBLE_EQ(r.above_p99, 1.0);
  EXPECT_NEAR(r.background_p95, 0.285, 0.01);
  EXPECT_EQ(r.objects, 1);
  EXPECT_EQ(r.objects_lit, 1);
}

TEST(EvidenceSeparation, EvidenceBlindToTheObjectsHasAucOneHalf) {
  cv::Mat mask = cv::Mat::zeros(100, 100, CV_8U);
  mask(cv::Rect(0, 0, 100, 50)).setTo(255);
  cv::Mat diff(100, 100, CV_32F);
  cv::RNG rng(7);
  rng.fill(diff, cv::RNG::UNIFORM, 0.0, 1.0);  // same distribution on and off the objects
  EvidenceSeparation s(0);
  s.add(evidence_of(diff), mask);
  const auto r = s.report();
  EXPECT_NEAR(r.auc, 0.5, 0.03);
  EXPECT_NEAR(r.above_p95, 0.05, 0.02);
  EXPECT_EQ(r.objects, 0);
}

TEST(EvidenceSeparation, ZeroTiesCountHalfAndInvalidPixelsAreLeftOut) {
  // All evidence 0 except half the object pixels at 0.5; the background is all 0, so its
  // 99th percentile is 0 and half of the objects stand above it.
  cv::Mat mask = cv::Mat::zeros(40, 40, CV_8U);
  mask(cv::Rect(10, 10, 10, 10)).setTo(255);
  cv::Mat diff = cv::Mat::zeros(40, 40, CV_32F);
  diff(cv::Rect(10, 10, 5, 10)).setTo(0.5);
  MotionEvidence e = evidence_of(diff);
  e.valid(cv::Rect(0, 30, 40, 10)).setTo(0);  // not seen: counted nowhere
  EvidenceSeparation s(0);
  s.add(e, mask, std::vector<cv::Rect2d>{cv::Rect2d(10, 10, 10, 10)});
  const auto r = s.report();
  EXPECT_EQ(r.background_pixels, 40 * 30 - 100);
  EXPECT_DOUBLE_EQ(r.background_p99, 0.0);
  EXPECT_DOUBLE_EQ(r.above_p99, 0.5);
  EXPECT_NEAR(r.auc, 0.5 * 1.0 + 0.5 * 0.5, 1e-9);
  EXPECT_EQ(r.objects_lit, 0);  // exactly half lit is not "more than half"
}

TEST(EvidenceSeparation, MaskOfAnotherSizeIsRefused) {
  EvidenceSeparation s;
  EXPECT_THROW(s.add(evidence_of(cv::Mat::zeros(10, 10, CV_32F)), cv::Mat::zeros(10, 12, CV_8U)), std::invalid_argument);
  EXPECT_THROW(s.add(evidence_of(cv::Mat::zeros(10, 10, CV_32F)), cv::Mat::zeros(10, 10, CV_32F)), std::invalid_argument);
}

}  // namespace
}  // namespace egotrack
