#include <gtest/gtest.h>

#include "egotrack/core/error.hpp"
#include "egotrack/tracking/track_manager.hpp"

using namespace egotrack;

namespace {

Cluster cluster_at(double cx, double cy, double w = 20, double h = 30, cv::Point2d v = {}) {
  Cluster c;
  c.num_particles = 100;
  c.mass = 0.5;
  c.mean = {cx, cy};
  c.box = cv::Rect2d(cx - w / 2, cy - h / 2, w, h);
  c.velocity = v;
  c.evidence = 0.5;
  return c;
}

EgoMotion still() {
  EgoMotion e;
  e.ok = true;
  return e;
}

EgoMotion shift(double tx, double ty) {
  EgoMotion e;
  e.ok = true;
  e.warp.params = {1, 0, tx, 0, 1, ty, 0, 0, 0, 0};
  e.warp.H_cur_prev = cv::Matx33d(1, 0, tx, 0, 1, ty, 0, 0, 1);
  return e;
}

const Track* find(const std::vector<Track>& ts, int id) {
  for (const auto& t : ts) {
    if (t.id == id) return &t;
  }
  return nullptr;
}

const Track* nearest(const std::vector<Track>& ts, cv::Point2d p) {
  const Track* best = nullptr;
  double bd = 1e18;
  for (const auto& t : ts) {
    const double d = cv::norm(t.centre - p);
    if (d < bd) bd = d, best = &t;
  }
  return best;
}

}  // namespace

TEST(TrackManager, IdsStableThroughACrossingFreeSequence) {
  TrackManager tm{TrackManagerConfig{}};
  int id_a = -1, id_b = -1;
  for (int f = 1; f <= 30; ++f) {
    const cv::Point2d a(20 + 4.0 * f, 50), b(300 - 3.0 * f, 180);
    const std::vector<Cluster> cs{cluster_at(a.x, a.y), cluster_at(b.x, b.y)};
    const auto& ts = tm.update(cs, still(), f);
    ASSERT_EQ(ts.size(), 2U) << "frame " << f;
    const Track* ta = nearest(ts, a);
    const Track* tb = nearest(ts, b);
    ASSERT_NE(ta, tb);
    if (f == 1) {
      id_a = ta->id, id_b = tb->id;
      EXPECT_NE(id_a, id_b);
    }
    EXPECT_EQ(ta->id, id_a) << "frame " << f;
    EXPECT_EQ(tb->id, id_b) << "frame " << f;
    EXPECT_LT(cv::norm(ta->centre - a), 3.0) << "frame " << f;
  }
  const Track* ta = find(tm.tracks(), id_a);
  ASSERT_NE(ta, nullptr);
  EXPECT_NEAR(ta->velocity.x, 4.0, 0.1);
  EXPECT_NEAR(ta->velocity.y, 0.0, 0.1);
  EXPECT_EQ(ta->age, 29);
  EXPECT_EQ(ta->hits, 30);
  EXPECT_EQ(static_cast<int>(ta->trail.size()), TrackManagerConfig{}.trail_length);
  EXPECT_GT(ta->confidence, 0.95);
  EXPECT_EQ(tm.confirmed().size(), 2U);
}

TEST(TrackManager, ConfirmsAfterNHitsAndEndsAfterMMisses) {
  TrackManagerConfig cfg;
  cfg.confirm_hits = 3;
  cfg.max_misses = 4;
  TrackManager tm{cfg};
  int f = 0;
  for (; f < 3; ++f) {
    const auto& ts = tm.update(std::vector<Cluster>{cluster_at(100 + 2.0 * f, 100)}, still(), f + 1);
    ASSERT_EQ(ts.size(), 1U);
    EXPECT_EQ(ts[0].state, f < 2 ? TrackState::Tentative : TrackState::Confirmed) << "hit " << f + 1;
  }
  const int id = tm.tracks()[0].id;
  for (int miss = 1; miss <= 4; ++miss) {
    const auto& ts = tm.update({}, still(), ++f);
    ASSERT_EQ(ts.size(), 1U);
    EXPECT_EQ(ts[0].id, id);
    EXPECT_EQ(ts[0].misses, miss);
    EXPECT_EQ(ts[0].state, miss < 4 ? TrackState::Confirmed : TrackState::Ended) << "miss " << miss;
  }
  EXPECT_TRUE(tm.confirmed().empty());
  EXPECT_TRUE(tm.update({}, still(), ++f).empty()) << "an ended track is reported once";
  // A new object gets a new id: ids are never reused.
  const auto& ts = tm.update(std::vector<Cluster>{cluster_at(100, 100)}, still(), ++f);
  ASSERT_EQ(ts.size(), 1U);
  EXPECT_GT(ts[0].id, id);
}

TEST(TrackManager, TentativeTracksThatEndAreDroppedSilently) {
  TrackManagerConfig cfg;
  cfg.max_misses = 1;
  TrackManager tm{cfg};
  tm.update(std::vector<Cluster>{cluster_at(100, 100)}, still(), 1);
  EXPECT_TRUE(tm.update({}, still(), 2).empty());
}

TEST(TrackManager, EgoMotionWarpIsAppliedBeforeAssociation) {
  // The camera pans 80 px a frame (beyond the 60 px gate) while the object walks 2 px a
  // frame: only carrying the track through the warp keeps its id.
  auto run = [](bool give_warp) {
    TrackManager tm{TrackManagerConfig{}};
    std::vector<int> ids;
    for (int f = 1; f <= 6; ++f) {
      const double x = 400 - 80.0 * f + 2.0 * f;
      const auto& ts = tm.update(std::vector<Cluster>{cluster_at(x, 120)}, give_warp ? shift(-80, 0) : still(), f);
      const Track* t = nearest(ts, {x, 120});
      ids.push_back(t->id);
    }
    return ids;
  };
  const auto with = run(true);
  for (int id : with) EXPECT_EQ(id, with.front());
  const auto without = run(false);
  EXPECT_NE(without.back(), without.front());
}

TEST(TrackManager, WarpMovesTheBoxAndRemovesEgoMotionFromVelocity) {
  TrackManager tm{TrackManagerConfig{}};
  for (int f = 1; f <= 10; ++f) {
    const double x = 100 + 10.0 * f + 1.0 * f;  // camera adds 10 px/frame, object 1 px/frame
    tm.update(std::vector<Cluster>{cluster_at(x, 120)}, shift(10, 0), f);
  }
  ASSERT_EQ(tm.tracks().size(), 1U);
  const Track& t = tm.tracks()[0];
  EXPECT_NEAR(t.velocity.x, 1.0, 0.1) << "own velocity, ego-motion removed";
  EXPECT_NEAR(t.centre.x, 210.0, 1.0);
  EXPECT_EQ(t.state, TrackState::Confirmed);
  // The trail is in the current frame's coordinates: one object step apart, not eleven.
  ASSERT_GE(t.trail.size(), 2U);
  EXPECT_NEAR(t.trail.back().x - t.trail[t.trail.size() - 2].x, 1.0, 0.3);
}

// A box that grows over a part on one side (a leg, a shadow, support that joins) changes its
// extent, not its velocity; an edge the frame border cuts says nothing of the motion.
TEST(TrackManager, EdgeVelocityKeepsTheMotionWhenTheBoxGrowsOnOneSide) {
  for (const bool edges : {true, false}) {
    TrackManagerConfig cfg;
    cfg.edge_velocity = edges;
    cfg.box_smoothing = 0.0;  // the measurement alone
    TrackManager tm{cfg};
    for (int f = 1; f <= 5; ++f) tm.update(std::vector<Cluster>{cluster_at(100 + 2.0 * f, 120)}, still(), f);
    ASSERT_EQ(tm.tracks().size(), 1U);
    EXPECT_NEAR(tm.tracks()[0].velocity.x, 2.0, 1e-9) << "a rigid box: both edges agree";
    // Frame 6: the object moves 2 px more, and its box grows by 30 px on the right.
    Cluster grown = cluster_at(112, 120, 20, 30);
    grown.box.width += 30;
    tm.update(std::vector<Cluster>{grown}, still(), 6);
    if (edges) {
      EXPECT_NEAR(tm.tracks()[0].velocity.x, 2.0, 1e-9);
    } else {
      EXPECT_NEAR(tm.tracks()[0].velocity.x, 17.0, 1e-9) << "the centre's displacement";
    }
  }
  // An object entering at the left border: the box's left edge stays on the border, the
  // right one moves 3 px per frame, which is the object's motion.
  TrackManagerConfig cfg;
  cfg.box_smoothing = 0.0;
  TrackManager tm{cfg};
  for (int f = 1; f <= 5; ++f) {
    Cluster c = cluster_at(0, 120, 20, 30);
    c.box = cv::Rect2d(-0.5, 105, 10.0 + 3.0 * f, 30);
    tm.update(std::vector<Cluster>{c}, still(), f, {320, 240});
  }
  ASSERT_EQ(tm.tracks().size(), 1U);
  EXPECT_NEAR(tm.tracks()[0].velocity.x, 3.0, 1e-9);
}

TEST(TrackManager, ZoomScalesTheBox) {
  TrackManagerConfig cfg;
  cfg.box_smoothing = 0.9;  // mostly prediction
  TrackManager tm{cfg};
  tm.update(std::vector<Cluster>{cluster_at(160, 120, 20, 40)}, still(), 1);
  EgoMotion zoom;
  zoom.ok = true;
  zoom.warp.params = {2, 0, -160, 0, 2, -120, 0, 0, 0, 0};  // x' = 2x - 160: zoom about (160, 120)
  zoom.warp.H_cur_prev = cv::Matx33d(2, 0, -160, 0, 2, -120, 0, 0, 1);
  const auto& ts = tm.update(std::vector<Cluster>{cluster_at(160, 120, 40, 80)}, zoom, 2);
  ASSERT_EQ(ts.size(), 1U);
  EXPECT_NEAR(ts[0].box.width, 40.0, 1e-9);
  EXPECT_NEAR(ts[0].box.height, 80.0, 1e-9);
}

TEST(TrackManager, StaticResidueStaysTentativeMoversAreConfirmed) {
  TrackManagerConfig cfg;  // min_own_speed 0.5 px/frame by default
  TrackManager tm{cfg};
  cv::RNG rng(23);
  for (int f = 1; f <= 15; ++f) {
    // Residue: stuck to the scene (moves exactly with the warp), jittering by a pixel.
    const double rx = 50 + 5.0 * f + rng.uniform(-1.0, 1.0), ry = 60 + rng.uniform(-1.0, 1.0);
    const double mx = 200 + 5.0 * f + 1.5 * f;  // a walker, 1.5 px/frame of its own
    tm.update(std::vector<Cluster>{cluster_at(rx, ry), cluster_at(mx, 180)}, shift(5, 0), f);
  }
  const auto confirmed = tm.confirmed();
  ASSERT_EQ(confirmed.size(), 1U);
  EXPECT_GT(confirmed[0].centre.y, 150.0) << "the walker";
  EXPECT_EQ(tm.tracks().size(), 2U) << "the residue is still tracked, but tentative";

  cfg.min_own_speed = 0.0;  // the hook off: residue is confirmed too
  TrackManager plain{cfg};
  for (int f = 1; f <= 5; ++f) plain.update(std::vector<Cluster>{cluster_at(50, 60)}, still(), f);
  EXPECT_EQ(plain.confirmed().size(), 1U);
}

TEST(TrackManager, OnItsBirthFrameTheClustersOwnShiftIsItsOwnSpeed) {
  // One hit to confirm (as at a big step): a cluster that measured its own shift of 12 px
  // over a 6-frame step moves 2 px/frame on its own and is confirmed when born; one whose
  // shift is 2 px over 6 frames (0.33 < min_own_speed 0.5), or that measured none, waits.
  TrackManagerConfig c;
  c.confirm_hits = 1;
  auto born = [&](bool measured, cv::Point2d s) {
    TrackManager tm(c);
    Cluster cl = cluster_at(100, 100);
    cl.shift_measured = measured;
    cl.shift = s;
    const auto& ts = tm.update(std::vector<Cluster>{cl}, still(), 7, {}, 6);
    return ts.size() == 1 ? ts[0].state : TrackState::Ended;
  };
  EXPECT_EQ(born(true, {12, 0}), TrackState::Confirmed);
  EXPECT_EQ(born(true, {0, 2}), TrackState::Tentative);
  EXPECT_EQ(born(false, {}), TrackState::Tentative);
}

TEST(TrackManager, GateForbidsFarAssociations) {
  TrackManagerConfig cfg;
  cfg.gate = 30;
  TrackManager tm{cfg};
  tm.update(std::vector<Cluster>{cluster_at(100, 100)}, still(), 1);
  const int first = tm.tracks()[0].id;
  const auto& ts = tm.update(std::vector<Cluster>{cluster_at(140, 100)}, still(), 2);
  ASSERT_EQ(ts.size(), 2U);  // the old track coasting and a new one
  EXPECT_NE(nearest(ts, {140, 100})->id, first);
}

TEST(TrackManager, TracksOutOfViewCoastUnreportedAndComeBackWithTheirId) {
  // A camera pan carries a confirmed track out of the 320x240 frame and back: out of view it
  // is not reported (but lives on: frames out of view are no misses); half out, its box is
  // clipped; back in view it is matched again with the same id.
  TrackManagerConfig cfg;
  cfg.max_misses = 2;  // frame 6 is a miss (in view), frame 7 would be the second
  TrackManager tm{cfg};
  const cv::Size frame(320, 240);
  for (int f = 1; f <= 4; ++f) tm.update(std::vector<Cluster>{cluster_at(280 + 2 * f, 100)}, still(), f, frame);
  const auto& in_view = tm.update(std::vector<Cluster>{cluster_at(290, 100)}, still(), 5, frame);
  ASSERT_EQ(in_view.size(), 1u);
  ASSERT_EQ(in_view[0].state, TrackState::Confirmed);
  const int id = in_view[0].id;
  // Box ~280-300 (own speed ~2 px/frame) shifted by +25: ~307-327, about 2/3 inside:
  // reported, clipped at x = 320.
  const auto& partly = tm.update(std::vector<Cluster>{}, shift(25, 0), 6, frame);
  ASSERT_EQ(partly.size(), 1u);
  EXPECT_NEAR(partly[0].box.x + partly[0].box.width, 320.0, 1e-9);
  EXPECT_LT(partly[0].box.width, 15.0);
  EXPECT_GT(partly[0].box.width, 10.0);
  // Another +20: ~329-349, outside: not reported, still alive.
  EXPECT_TRUE(tm.update(std::vector<Cluster>{}, shift(20, 0), 7, frame).empty());
  EXPECT_EQ(tm.confirmed().size(), 1u);
  // The camera pans back (-45): the object is seen at 300 again and keeps its id.
  const auto& back = tm.update(std::vector<Cluster>{cluster_at(300, 100)}, shift(-45, 0), 8, frame);
  ASSERT_EQ(back.size(), 1u);
  EXPECT_EQ(back[0].id, id);
  EXPECT_EQ(back[0].state, TrackState::Confirmed);
  // Without a frame size (or with min_visible_share 0) boxes are returned as they are.
  const auto& unclipped = tm.update(std::vector<Cluster>{}, shift(30, 0), 9);
  ASSERT_EQ(unclipped.size(), 1u);
  EXPECT_GT(unclipped[0].box.x, 320.0);

  // More than max_unseen frames out of view end it.
  cfg.max_unseen = 2;
  TrackManager gone{cfg};
  for (int f = 1; f <= 5; ++f) gone.update(std::vector<Cluster>{cluster_at(280 + 2 * f, 100)}, still(), f, frame);
  ASSERT_EQ(gone.confirmed().size(), 1u);
  gone.update(std::vector<Cluster>{}, shift(100, 0), 6, frame);
  gone.update(std::vector<Cluster>{}, still(), 7, frame);
  EXPECT_EQ(gone.confirmed().size(), 1u) << "2 frames out of view";
  gone.update(std::vector<Cluster>{}, still(), 8, frame);
  EXPECT_TRUE(gone.confirmed().empty()) << "3 frames out of view";
}

TEST(TrackManager, BackfillHandsOutTheTentativeBoxesOnConfirmation) {
  // Stride 6: one object at 6 px/frame, processed frames 1, 7, 13, 19. Confirmed on its third
  // hit (frame 19); its boxes of frames 7 and 13, as they would have been reported, come out
  // then and only then.
  TrackManagerConfig cfg;
  cfg.backfill = 30;
  TrackManager tm{cfg};
  const cv::Size frame(320, 240);
  tm.update({}, still(), 1, frame);
  EXPECT_TRUE(tm.backfilled().empty());
  std::vector<cv::Rect2d> tentative;
  for (int f : {7, 13}) {
    const auto& ts = tm.update(std::vector<Cluster>{cluster_at(100 + 6.0 * f, 100)}, still(), f, frame);
    ASSERT_EQ(ts.size(), 1u);
    EXPECT_EQ(ts[0].state, TrackState::Tentative);
    tentative.push_back(ts[0].box);
    EXPECT_TRUE(tm.backfilled().empty()) << "frame " << f << ": not confirmed yet";
  }
  const auto& ts = tm.update(std::vector<Cluster>{cluster_at(100 + 6.0 * 19, 100)}, still(), 19, frame);
  ASSERT_EQ(ts.size(), 1u);
  ASSERT_EQ(ts[0].state, TrackState::Confirmed);
  const auto& b = tm.backfilled();
  ASSERT_EQ(b.size(), 2u);
  EXPECT_EQ(b[0].frame, 7);
  EXPECT_EQ(b[1].frame, 13);
  for (std::size_t k = 0; k < 2; ++k) {
    EXPECT_EQ(b[k].id, ts[0].id);
    EXPECT_EQ(b[k].box, tentative[k]);
  }
  tm.update(std::vector<Cluster>{cluster_at(100 + 6.0 * 25, 100)}, still(), 25, frame);
  EXPECT_TRUE(tm.backfilled().empty()) << "handed out once";

  // Off by default; a cap keeps only the last boxes; a tentative track that ends gives none.
  TrackManager off{TrackManagerConfig{}};
  TrackManagerConfig one = cfg;
  one.backfill = 1;
  TrackManager capped{one};
  for (int f = 1; f <= 3; ++f) {
    off.update(std::vector<Cluster>{cluster_at(100 + 2.0 * f, 100)}, still(), f, frame);
    capped.update(std::vector<Cluster>{cluster_at(100 + 2.0 * f, 100)}, still(), f, frame);
  }
  EXPECT_TRUE(off.backfilled().empty());
  ASSERT_EQ(capped.backfilled().size(), 1u);
  EXPECT_EQ(capped.backfilled()[0].frame, 2);
  TrackManagerConfig quick = cfg;
  quick.max_misses = 1;
  TrackManager dropped{quick};
  dropped.update(std::vector<Cluster>{cluster_at(100, 100)}, still(), 1, frame);
  dropped.update({}, still(), 2, frame);
  dropped.update(std::vector<Cluster>{cluster_at(200, 200)}, still(), 3, frame);
  EXPECT_TRUE(dropped.backfilled().empty());
}

TEST(TrackManager, BadConfigNamesTheKey) {
  TrackManagerConfig c;
  c.confirm_hits = 0;
  try {
    TrackManager tm(c);
    ADD_FAILURE();
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("tracks.confirm_hits"), std::string::npos);
  }
  c = {};
  c.min_own_speed = -1;
  EXPECT_THROW(TrackManager{c}, ConfigError);
}

// ---- End to end on real footage (shared data; skipped when absent): two-pass ego-motion,
// test-side compensation, filter, clusters, tracks at half resolution (427x240). Only one
// object is annotated per DAVIS sequence, so precision can read low; particle precision and
// recall are what a filter sitting on compensation errors would fail.
#include <cstdio>

#include "egotrack/io/mot.hpp"
#include "filter_fixture.hpp"
#include "test_support.hpp"

TEST(TrackingRealFootage, DavisParticlesAndTracksFollowTheObject) {
  const auto root = egotrack::test::shared_data_dir();
  if (root.empty()) GTEST_SKIP() << "no shared data";
  struct Case {
    const char* name;
    double min_particle_precision, min_recall;
  };
  for (const Case c : {Case{"car-shadow", 0.8, 0.7}, Case{"dance-twirl", 0.8, 0.6}}) {
    const auto dir = root / "davis" / c.name;
    if (!std::filesystem::exists(dir / "gt.txt")) GTEST_SKIP() << dir;
    const auto run = egotrack::test::run_folder(dir / "JPEGImages", read_mot(dir / "gt.txt"), 0.5, TrackerConfig{});
    std::printf("%-12s particle precision %.3f  recall %.3f precision %.3f  MOTA %.3f IDF1 %.3f  ids %d\n", c.name,
                run.particle_precision, run.report.detection.recall, run.report.detection.precision,
                run.report.mot.mota, run.report.mot.idf1, run.report.mot.track_ids);
    EXPECT_GT(run.particle_precision, c.min_particle_precision) << c.name;
    EXPECT_GT(run.report.detection.recall, c.min_recall) << c.name;
  }
}
