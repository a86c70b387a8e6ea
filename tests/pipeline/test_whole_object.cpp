// The camel case (issue 13): an object several times larger than its moving edges. A large,
// weakly textured body walks across a panned, textured scene; the frame difference lights
// only its outline, so its track must come from more than that outline. The bar: one
// track whose box covers >= 70 % of the object on >= 80 % of its frames, with the default
// difference evidence (its moving interior and the band it uncovers join it) and with flow.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <map>
#include <string>

#include <opencv2/imgproc.hpp>

#include "egotrack/tracker.hpp"
#include "evidence_fixture.hpp"

using namespace egotrack;
using egotrack::test::smooth_texture;

namespace {

struct Camel {
  std::vector<Frame> frames;
  std::vector<cv::Rect> body;  // per frame, in frame pixels
};

// 320x240, 40 frames; the camera pans by (1.5, 0.5) px per frame, the 120x64 body moves by
// (2.5, 0) px per frame against the scene (elliptic, weak coarse texture, sensor noise).
Camel camel() {
  const cv::Size size(320, 240);
  const cv::Mat world = smooth_texture({480, 320}, 11, 1.5, 20, 230);
  const cv::Mat skin = smooth_texture({120, 64}, 12, 5.0, 120, 160);
  cv::Mat shape(skin.size(), CV_8U, cv::Scalar(0));
  cv::ellipse(shape, {60, 32}, {59, 31}, 0, 0, 360, cv::Scalar(255), cv::FILLED);
  cv::RNG rng(13);
  Camel c;
  for (int i = 0; i < 40; ++i) {
    const double cam_x = 20 + 1.5 * i, cam_y = 20 + 0.5 * i;
    const cv::Matx23d view(1, 0, -cam_x, 0, 1, -cam_y);
    cv::Mat img;
    cv::warpAffine(world, img, view, size, cv::INTER_LINEAR, cv::BORDER_REFLECT);
    const int bx = 40 + static_cast<int>(2.5 * i) - static_cast<int>(1.5 * i), by = 100 - static_cast<int>(0.5 * i);
    const cv::Rect r(bx, by, skin.cols, skin.rows);
    skin.copyTo(img(r), shape);
    cv::Mat noise(size, CV_16S);
    rng.fill(noise, cv::RNG::NORMAL, 0, 1.5);
    cv::Mat noisy;
    img.convertTo(noisy, CV_16S);
    noisy += noise;
    noisy.convertTo(img, CV_8U);
    Frame f;
    f.index = i + 1;
    f.gray = img;
    cv::cvtColor(img, f.color, cv::COLOR_GRAY2BGR);
    c.frames.push_back(f);
    c.body.push_back(r);
  }
  return c;
}

struct Coverage {
  double share_covered = 0;  // frames whose best track covers >= 70 % of the body
  int tracks_on_body = 0;    // confirmed ids that ever overlap the body by >= 30 % of their box
};

Coverage run(const TrackerConfig& config) {
  const Camel c = camel();
  Tracker tracker(config);
  std::map<int, int> covering;  // id -> frames it covers >= 70 % of the body
  std::map<int, bool> on_body;
  int frames = 0;
  for (std::size_t i = 0; i < c.frames.size(); ++i) {
    const auto& r = tracker.process(c.frames[i]);
    if (i < 3) continue;  // a track needs a few frames to be confirmed
    ++frames;
    const cv::Rect2d body(c.body[i]);
    for (const Track& t : r.confirmed()) {
      const double inter = (t.box & body).area();
      if (inter >= 0.3 * t.box.area()) on_body[t.id] = true;
      if (inter >= 0.7 * body.area()) ++covering[t.id];
    }
  }
  Coverage out;
  for (const auto& [id, n] : covering) out.share_covered = std::max(out.share_covered, static_cast<double>(n) / frames);
  out.tracks_on_body = static_cast<int>(on_body.size());
  return out;
}

}  // namespace

TEST(WholeObject, OneTrackCoversALargeWeaklyTexturedBody) {
  TrackerConfig config;
  config.threads = 1;
  // The default: the frame difference outlines the body; its moving interior (motion_region)
  // and the band it uncovers behind it (join_traces) make the rest of one cluster.
  ASSERT_EQ(config.evidence.kind, EvidenceKind::Difference);
  const Coverage diff = run(config);
  EXPECT_GE(diff.share_covered, 0.8);
  EXPECT_EQ(diff.tracks_on_body, 1);
  config.evidence.kind = EvidenceKind::Flow;
  const Coverage flow = run(config);
  EXPECT_GE(flow.share_covered, 0.8);
  EXPECT_EQ(flow.tracks_on_body, 1);
  // Without join_traces the band behind the body is a track of its own (not asserted: the record).
  config.evidence.kind = EvidenceKind::Difference;
  config.cluster.join_traces = false;
  const Coverage no_traces = run(config);
  config.cluster.join_traces = true;
  RecordProperty("without_join_traces_share_covered", std::to_string(no_traces.share_covered));
  // The compensated background model, for the record too (docs/evidence.md).
  config.evidence.kind = EvidenceKind::Background;
  const Coverage background = run(config);
  RecordProperty("background_share_covered", std::to_string(background.share_covered));
  std::printf("camel: difference covers %.2f of frames with %d track(s) (without join_traces %.2f with %d); flow %.2f "
              "with %d; background %.2f with %d\n",
              diff.share_covered, diff.tracks_on_body, no_traces.share_covered, no_traces.tracks_on_body,
              flow.share_covered, flow.tracks_on_body, background.share_covered, background.tracks_on_body);
}
