// End-to-end: the Tracker facade on generated sequences, scored with the evaluation module.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include <tbb/global_control.h>

#include "egotrack/compensation.hpp"
#include "egotrack/error.hpp"
#include "egotrack/evaluation.hpp"
#include "egotrack/synth.hpp"
#include "egotrack/tracker.hpp"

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
                                           ScoreCase{CameraMotion::Shake, {320, 240}, 3, 12},
                                           ScoreCase{CameraMotion::Mixed, {640, 480}, 4, 13},
                                           ScoreCase{CameraMotion::Shake, {640, 480}, 4, 14}));
