// The mono residual-flow evidence: it fills a moving, weakly textured body that the frame
// difference only outlines, and registration noise below its noise gate is not motion.
#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>

#include "egotrack/core/error.hpp"
#include "egotrack/evidence/compensation.hpp"
#include "egotrack/evidence/flow_evidence.hpp"
#include "evidence_fixture.hpp"
#include "registration_images.hpp"

using namespace egotrack;
using egotrack::test::filled_share;
using egotrack::test::make_frame;
using egotrack::test::shift;
using egotrack::test::smooth_texture;

namespace {

// A scene panned by (2, 1) px with a large, weakly textured body moving 3 px to the right on
// top of it: the body's interior looks almost the same from one frame to the next.
struct Scene {
  Frame prev, cur;
  cv::Rect body_cur;
};

Scene scene() {
  const cv::Size size(240, 180);
  const cv::Mat world = smooth_texture({400, 300}, 7, 1.5, 30, 220);
  const cv::Mat body = smooth_texture({90, 60}, 8, 6.0, 110, 150);  // weak, coarse texture
  auto render = [&](int cam_x, int cam_y, int body_x, int body_y) {
    cv::Mat img = world(cv::Rect(cam_x, cam_y, size.width, size.height)).clone();
    body.copyTo(img(cv::Rect(body_x, body_y, body.cols, body.rows)));
    return img;
  };
  Scene s;
  // The camera moves by (-2, -1) in the world, so the background moves by (+2, +1) in the image.
  s.prev = make_frame(render(60, 50, 60, 60), 1);
  s.cur = make_frame(render(58, 49, 65, 60), 2);  // the body: +5 px in the image, +3 against the scene
  s.body_cur = cv::Rect(65, 60, 90, 60);
  return s;
}

// The body's coarse texture has a mean gradient under 1 grey level per pixel, the default
// texture gate: with the gate at 0.5 its flow counts as measured.
FlowEvidenceConfig weak_texture_gate() {
  FlowEvidenceConfig c;
  c.min_texture = 0.5;
  return c;
}

TEST(FlowEvidence, FillsAWeaklyTexturedBodyThatTheDifferenceOutlines) {
  const Scene s = scene();
  FlowEvidence flow(weak_texture_gate());
  const MotionEvidence& fe = flow.compute(s.prev, s.cur, shift(2, 1));
  EXPECT_EQ(fe.model, "flow");
  EXPECT_TRUE(fe.trusted);
  ASSERT_EQ(fe.diff.type(), CV_32F);
  ASSERT_EQ(fe.integral.size(), cv::Size(241, 181));
  const double flow_share = filled_share(fe, s.body_cur);
  Compensator diff;
  const double diff_share = filled_share(diff.compute(s.prev, s.cur, shift(2, 1)), s.body_cur);
  EXPECT_GT(flow_share, 0.6);
  EXPECT_GT(flow_share, diff_share + 0.2) << "difference " << diff_share;
  // The background, registered exactly, carries (almost) no evidence.
  cv::Mat bg_mask = fe.valid.clone();
  bg_mask(cv::Rect(s.body_cur.x - 8, s.body_cur.y - 8, s.body_cur.width + 16, s.body_cur.height + 16)).setTo(0);
  EXPECT_LT(cv::mean(fe.diff, bg_mask)[0], 0.02);
}

TEST(FlowEvidence, RegistrationNoiseBelowTheGateIsNotMotion) {
  const Scene s = scene();
  FlowEvidence flow(weak_texture_gate());
  // The background is off by 0.3 px: residual flow everywhere, but at the noise level.
  const MotionEvidence& ev = flow.compute(s.prev, s.cur, shift(2.3, 1.0));
  cv::Mat bg_mask = ev.valid.clone();
  bg_mask(cv::Rect(s.body_cur.x - 8, s.body_cur.y - 8, s.body_cur.width + 16, s.body_cur.height + 16)).setTo(0);
  EXPECT_LT(cv::mean(ev.diff, bg_mask)[0], 0.05);
  EXPECT_GT(flow.noise(), 0.2);
  EXPECT_GT(cv::mean(ev.diff(s.body_cur))[0], 0.2);
}

TEST(FlowEvidence, UntrustedEgoMotionAndBadInput) {
  const Scene s = scene();
  FlowEvidence flow;
  EgoMotion failed;
  failed.ok = false;
  EXPECT_FALSE(flow.compute(s.prev, s.cur, failed).trusted);
  Frame small = make_frame(cv::Mat(90, 120, CV_8U, cv::Scalar(0)), 3);
  EXPECT_THROW(flow.compute(s.cur, small, shift(0, 0)), InputError);
  FlowEvidenceConfig bad;
  bad.scale = 0;
  EXPECT_THROW(FlowEvidence{bad}, ConfigError);
}

TEST(FlowEvidence, IsChosenByEvidenceKind) {
  EvidenceConfig c;
  c.kind = EvidenceKind::Flow;
  EXPECT_EQ(make_evidence_model(c, {})->name(), "flow");
  EXPECT_EQ(enum_from_string<EvidenceKind>("flow"), EvidenceKind::Flow);
  EXPECT_FALSE(enum_from_string<EvidenceKind>("flw").has_value());
}

}  // namespace
