// The compensated background model: after a few frames it fills a moving, weakly textured
// body that the frame difference only outlines; what the camera newly sees carries no
// evidence; a stopped body is absorbed only as fast as the age cap allows.
#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>

#include "egotrack/core/error.hpp"
#include "egotrack/evidence/background_evidence.hpp"
#include "egotrack/evidence/compensation.hpp"
#include "evidence_fixture.hpp"

using namespace egotrack;
using egotrack::test::filled_share;
using egotrack::test::shift;
using egotrack::test::smooth_texture;

namespace {

const cv::Size kSize(240, 180);

// A scene the camera pans by (2, 1) px per frame with a 90x60 weakly textured body on top.
struct Walk {
  cv::Mat world = smooth_texture({480, 300}, 7, 4.0, 40, 210);
  cv::Mat body = smooth_texture({90, 60}, 8, 6.0, 170, 200);  // weak texture, brighter than most of the scene

  // Frame t: the camera at (100 - 2t, 60 - t) in the world, the body at `body` in the image
  // (none when it lies outside).
  Frame frame(int t, cv::Point body_at) const {
    Frame f;
    f.index = t;
    f.gray = world(cv::Rect(100 - 2 * t, 60 - t, kSize.width, kSize.height)).clone();
    const cv::Rect r(body_at, body.size());
    if ((r & cv::Rect({0, 0}, kSize)) == r) body.copyTo(f.gray(r));
    return f;
  }
};

TEST(BackgroundEvidence, FillsAWeaklyTexturedBodyThatTheDifferenceOutlines) {
  const Walk w;
  BackgroundEvidence model;
  Compensator diff;
  // The model learns the empty scene for 8 frames; then the body walks in, 3 px per frame
  // against the scene (+5 in the image with the pan of +2). (Like every background model, it
  // takes what it saw first for background: a body present from the first frame is found
  // where it uncovers, and it leaves a ghost where it stood, for up to max_age frames.)
  auto body_at = [](int t) { return t < 8 ? cv::Point(1000, 1000) : cv::Point(20 + 5 * (t - 8), 60); };
  double model_share = 0, diff_share = 0;
  for (int t = 1; t <= 20; ++t) {
    const Frame prev = w.frame(t - 1, body_at(t - 1)), cur = w.frame(t, body_at(t));
    const MotionEvidence& ev = model.compute(prev, cur, shift(2, 1));
    if (t < 20) continue;
    EXPECT_EQ(ev.model, "background");
    EXPECT_TRUE(ev.trusted);
    ASSERT_EQ(ev.diff.type(), CV_32F);
    ASSERT_EQ(ev.integral.size(), cv::Size(kSize.width + 1, kSize.height + 1));
    const cv::Rect body(body_at(t), w.body.size());
    model_share = filled_share(ev, body);
    diff_share = filled_share(diff.compute(prev, cur, shift(2, 1)), body);
    cv::Mat bg_mask = ev.valid.clone();
    bg_mask(cv::Rect(body.x - 8, body.y - 8, body.width + 16, body.height + 16)).setTo(0);
    EXPECT_LT(cv::mean(ev.diff, bg_mask)[0], 0.02);
    // The strip the camera newly sees (left and top, 2 and 1 px per frame) is not in R.
    EXPECT_EQ(ev.valid.at<uchar>(90, 0), 0);
  }
  EXPECT_GT(model_share, 0.6);
  EXPECT_GT(model_share, diff_share + 0.2) << "difference " << diff_share;
}

TEST(BackgroundEvidence, AStoppedBodyIsAbsorbedOnlyAsFastAsTheAgeCapAllows) {
  const Walk w;
  BackgroundEvidenceConfig c;
  c.max_age = 10;
  BackgroundEvidence model(c);
  // The camera pans over the empty scene for 20 frames; then a body appears that stands still
  // in the world (it moves with the scene in the image, by the pan).
  const cv::Point nowhere(1000, 1000);
  auto at = [&](int t) { return t <= 20 ? nowhere : cv::Point(40 + 2 * (t - 21), 40 + (t - 21)); };
  double first = 0, after5 = 0, after20 = 0;
  for (int t = 1; t <= 41; ++t) {
    const MotionEvidence& ev = model.compute(w.frame(t - 1, at(t - 1)), w.frame(t, at(t)), shift(2, 1));
    if (t < 21) continue;
    const double m = cv::mean(ev.diff(cv::Rect(at(t), w.body.size())))[0];
    if (t == 21) first = m;
    if (t == 26) after5 = m;
    if (t == 41) after20 = m;
  }
  EXPECT_GT(first, 0.2);
  EXPECT_GT(after5, 0.5 * first) << "absorbed within 5 frames";
  EXPECT_LT(after20, 0.2 * first) << "not absorbed after twice max_age";
}

TEST(BackgroundEvidence, UntrustedEgoMotionRestartsAndBadInputThrows) {
  const Walk w;
  BackgroundEvidence model;
  EgoMotion failed;
  failed.ok = false;
  const MotionEvidence& ev = model.compute(w.frame(0, {20, 60}), w.frame(1, {25, 60}), failed);
  EXPECT_FALSE(ev.trusted);
  Frame small;
  small.index = 3;
  small.gray = cv::Mat(90, 120, CV_8U, cv::Scalar(0));
  EXPECT_THROW(model.compute(w.frame(1, {25, 60}), small, shift(0, 0)), InputError);
  BackgroundEvidenceConfig bad;
  bad.min_age = 40;  // above max_age
  EXPECT_THROW(BackgroundEvidence{bad}, ConfigError);
  bad = {};
  bad.cell = 0;
  EXPECT_THROW(BackgroundEvidence{bad}, ConfigError);
}

TEST(BackgroundEvidence, IsChosenByEvidenceKind) {
  EvidenceConfig c;
  c.kind = EvidenceKind::Background;
  EXPECT_EQ(make_evidence_model(c, {})->name(), "background");
  EXPECT_EQ(enum_from_string<EvidenceKind>("background"), EvidenceKind::Background);
}

}  // namespace
