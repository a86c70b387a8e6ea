// GhostSuppression (evidence/ghost_suppression.hpp): at a stride, where an object was is no
// evidence; at no stride, or after a failed ego-motion, the evidence passes through.
#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>

#include "egotrack/core/warp.hpp"
#include "egotrack/evidence/ghost_suppression.hpp"
#include "registration_images.hpp"

using namespace egotrack;

namespace {

// A bright 24 px square 40 px farther right in each frame, over a still texture.
Frame square_frame(const cv::Mat& background, int k, int index) {
  cv::Mat img = background.clone();
  cv::rectangle(img, cv::Rect(40 + 40 * k, 100, 24, 24), cv::Scalar(250), cv::FILLED);
  return test::make_frame(img, index);
}

EgoMotion still(bool ok = true) {
  EgoMotion e;
  e.warp = make_warp(WarpModelKind::Affine, std::array<double, 6>{1, 0, 0, 0, 1, 0}, {320, 240});
  e.ok = ok;
  return e;
}

}  // namespace

TEST(GhostSuppression, AtAStrideWhereTheObjectWasIsNoEvidence) {
  const cv::Mat background = test::random_texture({320, 240}, 5);
  const Frame f0 = square_frame(background, 0, 1), f1 = square_frame(background, 1, 7),
              f2 = square_frame(background, 2, 13);
  const EvidenceConfig ec;
  const CompensationConfig cc;
  auto model = make_evidence_model(ec, cc);
  GhostSuppression ghosts(ec, cc);

  const MotionEvidence& first = model->compute(f0, f1, still());
  EXPECT_EQ(&ghosts.apply(first, f0, f1, still()), &first) << "no older frame yet: passed through";

  const MotionEvidence& plain = model->compute(f1, f2, still());
  const double was_plain = plain.window_mean(84, 104, 100, 120), now_plain = plain.window_mean(124, 104, 140, 120);
  const MotionEvidence& out = ghosts.apply(plain, f1, f2, still());
  ASSERT_NE(&out, &plain);
  EXPECT_GT(was_plain, 0.1) << "the plain difference shows where the square was";
  EXPECT_LT(out.window_mean(84, 104, 100, 120), 0.1 * was_plain) << "suppressed: where it was";
  EXPECT_NEAR(out.window_mean(124, 104, 140, 120), now_plain, 1e-9) << "kept: where it is";
  // The clusters' motion region compares current with warped_prev: without them it is off.
  ASSERT_FALSE(plain.current.empty());
  EXPECT_EQ(out.current.data, plain.current.data) << "the current frame is passed on";
  EXPECT_EQ(out.warped_prev.data, plain.warped_prev.data);
}

TEST(GhostSuppression, PassesThroughWithoutAStrideOrAfterAFailedEgoMotion) {
  const cv::Mat background = test::random_texture({320, 240}, 5);
  const EvidenceConfig ec;
  const CompensationConfig cc;
  auto model = make_evidence_model(ec, cc);
  {
    GhostSuppression ghosts(ec, cc);  // consecutive frames: nothing to suppress
    const Frame a = square_frame(background, 0, 1), b = square_frame(background, 1, 2), c = square_frame(background, 2, 3);
    (void)ghosts.apply(model->compute(a, b, still()), a, b, still());
    const MotionEvidence& e = model->compute(b, c, still());
    EXPECT_EQ(&ghosts.apply(e, b, c, still()), &e);
  }
  {
    GhostSuppression ghosts(ec, cc);  // the older pair's warp is not known: no composition
    const Frame a = square_frame(background, 0, 1), b = square_frame(background, 1, 7), c = square_frame(background, 2, 13);
    (void)ghosts.apply(model->compute(a, b, still(false)), a, b, still(false));
    const MotionEvidence& e = model->compute(b, c, still());
    EXPECT_EQ(&ghosts.apply(e, b, c, still()), &e);
  }
}
