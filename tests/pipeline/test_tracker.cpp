// End-to-end: the Tracker facade on generated sequences, scored with the evaluation module.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>

#include <opencv2/imgproc.hpp>
#include <tbb/global_control.h>

#include "egotrack/evidence/compensation.hpp"
#include "egotrack/core/error.hpp"
#include "egotrack/evaluation/metrics.hpp"
#include "egotrack/synthetic/planar_scene.hpp"
#include "egotrack/tracker.hpp"
#include "registration_images.hpp"

using namespace egotrack;

namespace {

struct RunResult {
  std::vector<BoxRecord> tracks;
  EvaluationReport report;
};

RunResult run_tracker(const SynthSequence& seq, const TrackerConfig& config = {}) {
  Tracker tracker(config);
  RunResult out;
  for (const Frame& f : seq.frames) {
    const auto& r = tracker.process(f);
    for (const Track& t : r.tracks) {
      if (t.state == TrackState::Confirmed) out.tracks.push_back({r.frame, t.id, t.box, t.confidence, -1});
    }
  }
  out.report = evaluate(seq.ground_truth, out.tracks, EvaluationOptions{});
  return out;
}

SynthConfig synth(CameraMotion camera, cv::Size size, int objects, unsigned seed) {
  SynthConfig c;
  c.camera = camera;
  c.size = size;
  c.objects = objects;
  c.seed = seed;
  c.frames = 60;
  return c;
}

}  // namespace

TEST(Tracker, FirstFrameHasNoEvidence) {
  auto seq = generate_synthetic(synth(CameraMotion::Pan, {160, 120}, 1, 3));
  Tracker tracker;
  const auto& r = tracker.process(seq.frames[0]);
  EXPECT_TRUE(r.first);
  EXPECT_EQ(r.evidence, nullptr);
  EXPECT_TRUE(r.particles.empty());
  const auto& r2 = tracker.process(seq.frames[1]);
  EXPECT_FALSE(r2.first);
  ASSERT_NE(r2.evidence, nullptr);
  EXPECT_TRUE(r2.ego.ok);
  EXPECT_FALSE(r2.particles.empty());
}

TEST(Tracker, RejectsChangingFrameSize) {
  auto a = generate_synthetic(synth(CameraMotion::Pan, {160, 120}, 1, 3));
  auto b = generate_synthetic(synth(CameraMotion::Pan, {200, 120}, 1, 3));
  Tracker tracker;
  (void)tracker.process(a.frames[0]);
  EXPECT_THROW((void)tracker.process(b.frames[1]), InputError);
}

TEST(Tracker, RejectsBadConfigNamingTheKey) {
  TrackerConfig c;
  c.filter.n_min = 10;
  c.filter.n_max = 5;
  try {
    Tracker t(c);
    FAIL() << "no error";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("filter.n_min"), std::string::npos);
  }
}

// Issue 3: particles concentrate on a moving object within 5 frames of its appearance, on
// generated sequences through the whole pipeline (estimated ego-motion). An object appears
// when its box first lies wholly inside the frame; 5 frames later the particles must have
// found it: at least 5 % of the weight inside its box (grown by 4 px), at a density at least
// 10x that over the background (the frame outside every object's box: where seed 001's
// particles stayed, on compensation errors). Objects the evidence cannot show are left out:
// one that moves along its own stripes leaves the compensated difference near 0 (mean under
// 0.02 in its box; the noise floor is 0.04), and no difference-image filter can see it.
TEST(Tracker, AtAStrideWhereAnObjectWasIsNoEvidence) {
  // Every 6th frame (indices 1, 7, 13): a bright 24 px square jumps 40 px per processed frame
  // over a still textured background, so the difference of 7 -> 13 shows it at 13's place and
  // at 7's. With ghost_suppression the evidence at 7's place is gone, at 13's it stays.
  const cv::Mat background = test::random_texture({320, 240}, 5);
  auto frame_at = [&](int k) {
    cv::Mat img = background.clone();
    cv::rectangle(img, cv::Rect(40 + 40 * k, 100, 24, 24), cv::Scalar(250), cv::FILLED);
    return test::make_frame(img, 1 + 6 * k);
  };
  // two_buffers: the frames come in two buffers filled in turn, as egotrack track reads them.
  auto evidence_at = [&](bool suppress, int x, bool two_buffers = false) {
    TrackerConfig c;
    c.ghost_suppression = suppress;
    c.threads = 1;
    Tracker tracker(c);
    const TrackerResult* r = nullptr;
    Frame buffers[2];
    for (int k = 0; k < 3; ++k) {
      Frame& f = buffers[k % 2];
      if (two_buffers) {
        const Frame fresh = frame_at(k);
        if (f.gray.empty()) f.gray.create(fresh.gray.size(), CV_8UC1);
        fresh.gray.copyTo(f.gray);  // into the buffer's own pixels, as FrameSequence::next(Frame&)
        f.index = fresh.index;
      } else {
        f = frame_at(k);
      }
      r = &tracker.process(f);
    }
    EXPECT_TRUE(r->ego.ok);
    return r->evidence->window_mean(x + 4, 104, x + 20, 120);  // inside the square, off its edges
  };
  const double now_on = evidence_at(true, 120), was_on = evidence_at(true, 80);
  EXPECT_EQ(evidence_at(true, 80, true), was_on) << "a source that reuses two buffers gives the same evidence";
  EXPECT_EQ(evidence_at(true, 120, true), now_on);
  const double now_off = evidence_at(false, 120), was_off = evidence_at(false, 80);
  EXPECT_GT(now_on, 0.1) << "the object is evidence";
  EXPECT_NEAR(now_on, now_off, 0.02 + 0.1 * now_off) << "where it is stays evidence";
  EXPECT_GT(was_off, 0.5 * now_off) << "without it, where it was is evidence too";
  EXPECT_LT(was_on, 0.1 * now_on) << "with it, where it was is not";
}

TEST(Tracker, AtAStrideTheBoxFollowsATurn) {
  // Every 6th frame: a 24 px square goes right 40 px per processed frame, then turns down.
  // Smoothed per frame (box_smoothing^6 over a step) the box is where the square is on the
  // first frames after the turn; smoothed per processed frame (0.5) it would still be half a
  // step (28 px) off along the old direction.
  const cv::Mat background = test::random_texture({320, 240}, 5);
  auto place = [](int k) { return k <= 4 ? cv::Point(40 + 40 * k, 40) : cv::Point(200, 40 + 40 * (k - 4)); };
  TrackerConfig c;
  c.threads = 1;
  Tracker tracker(c);
  for (int k = 0; k <= 7; ++k) {
    cv::Mat img = background.clone();
    cv::rectangle(img, cv::Rect(place(k), cv::Size(24, 24)), cv::Scalar(250), cv::FILLED);
    const auto& r = tracker.process(test::make_frame(img, 1 + 6 * k));
    if (k < 5) continue;
    const cv::Point2d truth = cv::Point2d(place(k)) + cv::Point2d(12, 12);
    double best = 1e9;
    for (const Track& t : r.tracks) {
      if (t.state == TrackState::Confirmed) best = std::min(best, cv::norm(t.centre - truth));
    }
    EXPECT_LT(best, 6.0) << "processed frame " << k << " (frame " << 1 + 6 * k << ")";
  }
}

TEST(Tracker, AtAStrideConfirmationCountsFramesNotProcessedFrames) {
  // A 24 px square moving 2 px per frame. Every frame: confirmed on its third hit (frame 4).
  // Every 6th frame a hit carries 6 frames of evidence, so the 3 frames confirm_hits asks
  // for are one hit, and the cluster's own shift (12 px) shows on that pair that it moves:
  // confirmed on frame 7, the first with output (counting processed frames: 19). Without the
  // shift (motion_region off) the own speed needs later hits. join_traces is off: every frame,
  // the uniform square's trailing band joins its leading edge on the second hit, the box grows
  // back over the square and its centre, from which the own speed is measured, moves back
  // with it (confirmed a frame later, on frame 5); this test counts hits, not boxes.
  const cv::Mat background = test::random_texture({320, 240}, 5);
  auto first_confirmed = [&](int stride, bool motion_region = true) {
    TrackerConfig c;
    c.threads = 1;
    c.cluster.motion_region = motion_region;
    c.cluster.join_traces = false;
    Tracker tracker(c);
    for (int k = 0; k <= 5; ++k) {
      cv::Mat img = background.clone();
      cv::rectangle(img, cv::Rect(40 + 2 * stride * k, 100, 24, 24), cv::Scalar(250), cv::FILLED);
      const auto& r = tracker.process(test::make_frame(img, 1 + stride * k));
      for (const Track& t : r.tracks) {
        if (t.state == TrackState::Confirmed) return r.frame;
      }
    }
    return 0;
  };
  EXPECT_EQ(first_confirmed(1), 4);
  EXPECT_EQ(first_confirmed(6), 7);
  EXPECT_GT(first_confirmed(6, false), 7);
}

TEST(Tracker, BackfillComesWithTheFrameThatConfirms) {
  // tracks.backfill: the result of the frame that confirms the square's track carries its
  // boxes of the earlier processed frames (7 at stride 6, confirmed on 13: confirm_hits 9
  // frames, 2 hits of 6), once.
  const cv::Mat background = test::random_texture({320, 240}, 5);
  TrackerConfig c;
  c.threads = 1;
  c.tracks.backfill = 30;
  c.tracks.confirm_hits = 9;
  Tracker tracker(c);
  std::vector<BoxRecord> handed;
  int confirmed_on = 0;
  for (int k = 0; k <= 5; ++k) {
    cv::Mat img = background.clone();
    cv::rectangle(img, cv::Rect(40 + 40 * k, 100, 24, 24), cv::Scalar(250), cv::FILLED);
    const auto& r = tracker.process(test::make_frame(img, 1 + 6 * k));
    handed.insert(handed.end(), r.backfill.begin(), r.backfill.end());
    for (const Track& t : r.tracks) {
      if (t.state == TrackState::Confirmed && confirmed_on == 0) confirmed_on = r.frame;
    }
  }
  ASSERT_EQ(confirmed_on, 13);
  ASSERT_EQ(handed.size(), 1u);
  EXPECT_EQ(handed[0].frame, 7);
  EXPECT_NEAR(handed[0].box.x + 0.5 * handed[0].box.width, 40 + 40 * 1 + 12, 6.0);
}

TEST(Tracker, ParticlesGatherOnAnEnteringObjectWithinFiveFrames) {
  int checked = 0;
  for (const unsigned seed : {1u, 2u, 3u, 4u, 5u}) {
    const SynthConfig c = synth(CameraMotion::Mixed, {320, 240}, 3, seed);
    const auto seq = generate_synthetic(c);
    const cv::Rect2d frame(0, 0, c.size.width, c.size.height);
    std::map<int, int> appears;  // gt id -> first frame wholly in view
    for (const auto& g : seq.ground_truth) {
      const bool inside = g.box.x >= 1 && g.box.y >= 1 && g.box.x + g.box.width <= frame.width - 1 &&
                          g.box.y + g.box.height <= frame.height - 1;
      if (g.confidence == 0.0 || !inside) continue;
      if (!appears.count(g.id) || g.frame < appears[g.id]) appears[g.id] = g.frame;
    }
    std::map<int, int> check_at;  // frame -> gt id
    for (const auto& [id, f0] : appears) {
      if (f0 > 1 && f0 + 5 <= c.frames) check_at[f0 + 5] = id;
    }
    Tracker tracker;
    for (const Frame& f : seq.frames) {
      const auto& r = tracker.process(f);
      const auto it = check_at.find(r.frame);
      if (it == check_at.end()) continue;
      std::vector<cv::Rect2d> all;  // every object's box this frame, grown alike
      cv::Rect2d box;
      for (const auto& g : seq.ground_truth) {
        if (g.frame != r.frame) continue;
        const cv::Rect2d grown = cv::Rect2d(g.box.x - 4, g.box.y - 4, g.box.width + 8, g.box.height + 8) & frame;
        all.push_back(grown);
        if (g.id == it->second) box = grown;
      }
      ASSERT_GT(box.area(), 0.0);
      const cv::Rect px(cv::Point(int(box.x), int(box.y)), cv::Point(int(box.x + box.width), int(box.y + box.height)));
      const double evidence = r.evidence->window_mean(px.x, px.y, px.x + px.width, px.y + px.height);
      const double inside = weight_inside(r.particles, {box});
      cv::Mat covered(c.size, CV_8U, cv::Scalar(0));
      for (const auto& b : all) covered(cv::Rect(b)) = 255;
      const double object_share = cv::countNonZero(covered) / frame.area();
      const double background_density = (1.0 - weight_inside(r.particles, all)) / (1.0 - object_share);
      const double density = inside / (box.area() / frame.area());
      std::printf("seed %u object %d in view from frame %d: evidence %.3f, weight inside %.3f, density %.1fx the "
                  "background's\n",
                  seed, it->second, appears[it->second], evidence, inside, density / std::max(background_density, 1e-9));
      if (evidence < 0.02) continue;
      EXPECT_GE(inside, 0.05) << "seed " << seed << " object " << it->second;
      EXPECT_GE(density, 10.0 * background_density) << "seed " << seed << " object " << it->second;
      ++checked;
    }
  }
  EXPECT_GE(checked, 4) << "the generated sequences must have visible objects that enter";
}

// Issue 3: F1 >= 0.75 at IoU 0.5 and IDF1 >= 0.6 on generated sequences (320x240 and
// 640x480, 60 frames, 3-4 objects, mixed and shaking cameras).
struct ScoreCase {
  CameraMotion camera;
  cv::Size size;
  int objects;
  unsigned seed;
};

class TrackerScores : public ::testing::TestWithParam<ScoreCase> {};

TEST_P(TrackerScores, MeetsF1AndIdf1) {
  const auto p = GetParam();
  const auto seq = generate_synthetic(synth(p.camera, p.size, p.objects, p.seed));
  const auto r = run_tracker(seq);
  const auto& d = r.report.detection;
  std::printf("%s %dx%d objects %d seed %u: P %.3f R %.3f F1 %.3f IDF1 %.3f MOTA %.3f IDSW %d\n",
              std::string(to_string(p.camera)).c_str(), p.size.width, p.size.height, p.objects, p.seed, d.precision,
              d.recall, d.f1, r.report.mot.idf1, r.report.mot.mota, r.report.mot.id_switches);
  EXPECT_GE(d.f1, 0.75);
  EXPECT_GE(r.report.mot.idf1, 0.6);
}

INSTANTIATE_TEST_SUITE_P(Synthetic, TrackerScores,
                         ::testing::Values(ScoreCase{CameraMotion::Mixed, {320, 240}, 3, 11},
                                           ScoreCase{CameraMotion::Shake, {640, 480}, 4, 14},
                                           ScoreCase{CameraMotion::Shake, {320, 240}, 3, 12},
                                           ScoreCase{CameraMotion::Mixed, {640, 480}, 4, 13}));

// Issue 13, item 5: the same scene at twice the width is tracked with twice the pixel sizes
// (KLD bins, window, noise, cluster cell, gate), and finds the same objects in twice the pixels.
TEST(Tracker, TheSameSceneAtTwiceTheWidthGivesTheSameAnswer) {
  SynthConfig c = synth(CameraMotion::Mixed, {320, 240}, 3, 11);
  c.frames = 40;
  const auto small = generate_synthetic(c);
  SynthSequence large = small;
  for (Frame& f : large.frames) {
    cv::Mat color, gray;
    cv::resize(f.color, color, {640, 480}, 0, 0, cv::INTER_LINEAR);
    cv::cvtColor(color, gray, cv::COLOR_BGR2GRAY);
    f.color = color;
    f.gray = gray;
  }
  for (auto& g : large.ground_truth) g.box = cv::Rect2d(2 * g.box.x, 2 * g.box.y, 2 * g.box.width, 2 * g.box.height);

  TrackerConfig config;
  EXPECT_EQ(config.pixel_scale_width, 320) << "on by default";
  Tracker at_large(config);
  at_large.process(large.frames[0]);
  EXPECT_EQ(at_large.effective_config().filter.bin_size, config.filter.bin_size) << "scaled at the first filter step";
  at_large.process(large.frames[1]);
  EXPECT_DOUBLE_EQ(at_large.effective_config().filter.bin_size, 2 * config.filter.bin_size);
  EXPECT_DOUBLE_EQ(at_large.effective_config().tracks.gate, 2 * config.tracks.gate);
  EXPECT_EQ(at_large.config().filter.bin_size, config.filter.bin_size);

  const double f1_small = run_tracker(small, config).report.detection.f1;
  const double f1_large = run_tracker(large, config).report.detection.f1;
  TrackerConfig unscaled = config;
  unscaled.pixel_scale_width = 0;
  const double f1_unscaled = run_tracker(large, unscaled).report.detection.f1;
  std::printf("F1: 320x240 %.3f, 640x480 scaled %.3f, unscaled %.3f\n", f1_small, f1_large, f1_unscaled);
  EXPECT_GE(f1_small, 0.75);
  EXPECT_NEAR(f1_large, f1_small, 0.05);
}
