#include <algorithm>
#include <array>

#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>

#include "egotrack/tracking/clustering.hpp"
#include "egotrack/core/error.hpp"
#include "egotrack/core/warp.hpp"
#include "evidence_fixture.hpp"

using namespace egotrack;

namespace {

const cv::Size kSize{320, 240};

MotionEvidence make_evidence(const cv::Mat& diff) {
  MotionEvidence ev;
  ev.frame = 1;
  ev.trusted = true;
  ev.diff = diff;
  ev.valid = cv::Mat(diff.size(), CV_8U, cv::Scalar(255));
  cv::integral(diff, ev.integral, CV_64F);
  return ev;
}

MotionEvidence empty_evidence() { return make_evidence(cv::Mat(kSize, CV_32F, cv::Scalar(0))); }

void add_group(std::vector<Particle>& out, cv::RNG& rng, int n, cv::Point2d centre, double sigma, cv::Point2f v,
               float weight) {
  for (int i = 0; i < n; ++i) {
    out.push_back({static_cast<float>(centre.x + rng.gaussian(sigma)), static_cast<float>(centre.y + rng.gaussian(sigma)),
                   v.x, v.y, weight});
  }
}

struct Moments {
  double mass = 0;
  cv::Point2d mean;
  cv::Matx22d cov;
};

Moments moments(std::span<const Particle> ps) {
  Moments m;
  for (const auto& p : ps) m.mass += p.weight, m.mean += cv::Point2d(p.x, p.y) * p.weight;
  m.mean *= 1.0 / m.mass;
  for (const auto& p : ps) {
    const double dx = p.x - m.mean.x, dy = p.y - m.mean.y;
    m.cov += cv::Matx22d(dx * dx, dx * dy, dx * dy, dy * dy) * (p.weight / m.mass);
  }
  return m;
}

}  // namespace

TEST(Clustering, TwoSeparatedGroupsGiveTwoClustersWithTheirStatistics) {
  cv::RNG rng(3);
  std::vector<Particle> ps;
  add_group(ps, rng, 300, {60, 50}, 3.0, {2.0f, 0.0f}, 1.0f / 500);
  add_group(ps, rng, 200, {220, 160}, 5.0, {-1.0f, 0.5f}, 1.0f / 500);
  const auto truth_a = moments(std::span(ps).first(300));
  const auto truth_b = moments(std::span(ps).subspan(300));

  ClusterConfig cfg;
  cfg.grow_box = false;
  const auto clusters = cluster_particles(ps, empty_evidence(), cfg);
  ASSERT_EQ(clusters.size(), 2U);
  const auto& a = clusters[0];  // heavier first
  const auto& b = clusters[1];
  EXPECT_EQ(a.num_particles, 300);
  EXPECT_EQ(b.num_particles, 200);
  EXPECT_NEAR(a.mass, 0.6, 1e-5);
  EXPECT_NEAR(b.mass, 0.4, 1e-5);
  EXPECT_NEAR(a.mean.x, truth_a.mean.x, 1e-3);
  EXPECT_NEAR(a.mean.y, truth_a.mean.y, 1e-3);
  EXPECT_NEAR(b.mean.x, truth_b.mean.x, 1e-3);
  for (int i = 0; i < 4; ++i) {
    EXPECT_NEAR(a.covariance.val[i], truth_a.cov.val[i], 1e-3);
    EXPECT_NEAR(b.covariance.val[i], truth_b.cov.val[i], 1e-3);
  }
  EXPECT_NEAR(a.covariance(0, 0), 9.0, 2.0);  // and it is the spread we drew
  EXPECT_NEAR(a.velocity.x, 2.0, 1e-5);
  EXPECT_NEAR(b.velocity.y, 0.5, 1e-5);
  // Core box: mean +- sqrt(3) sigma.
  EXPECT_NEAR(a.box.width, 2 * std::sqrt(3.0 * truth_a.cov(0, 0)), 1e-2);
  EXPECT_TRUE(a.box.contains(a.mean));
}

TEST(Clustering, BoxGrowsToTheSupportBlob) {
  cv::Mat d(kSize, CV_32F, cv::Scalar(0));
  const cv::Rect object(100, 80, 40, 30);
  d(object).setTo(0.5f);
  d(cv::Rect(170, 80, 10, 10)).setTo(0.5f);  // a separate blob nearby must not be included
  const auto ev = make_evidence(d);
  cv::RNG rng(5);
  std::vector<Particle> ps;
  add_group(ps, rng, 200, {120, 95}, 2.0, {0, 0}, 1.0f / 200);

  ClusterConfig cfg;
  auto grown = cluster_particles(ps, ev, cfg);
  ASSERT_EQ(grown.size(), 1U);
  EXPECT_DOUBLE_EQ(grown[0].box.x, object.x - 0.5);
  EXPECT_DOUBLE_EQ(grown[0].box.y, object.y - 0.5);
  EXPECT_DOUBLE_EQ(grown[0].box.width, object.width);
  EXPECT_DOUBLE_EQ(grown[0].box.height, object.height);
  EXPECT_NEAR(grown[0].evidence, 0.5, 1e-9);

  cfg.grow_box = false;
  auto core = cluster_particles(ps, ev, cfg);
  ASSERT_EQ(core.size(), 1U);
  EXPECT_LT(core[0].box.width, 15.0);
}

TEST(Clustering, TwoClustersOnOneBlobMerge) {
  cv::Mat d(kSize, CV_32F, cv::Scalar(0));
  d(cv::Rect(60, 100, 120, 20)).setTo(1.0f);  // one long object
  cv::RNG rng(9);
  std::vector<Particle> ps;
  // Two particle clouds 65 px apart (not one grid component) on the same support blob.
  add_group(ps, rng, 100, {85, 110}, 2.0, {1, 0}, 1.0f / 200);
  add_group(ps, rng, 100, {150, 110}, 2.0, {3, 0}, 1.0f / 200);
  ClusterConfig separate;
  separate.grow_box = false;
  ASSERT_EQ(cluster_particles(ps, make_evidence(d), separate).size(), 2U);
  const auto clusters = cluster_particles(ps, make_evidence(d), ClusterConfig{});
  ASSERT_EQ(clusters.size(), 1U);
  EXPECT_EQ(clusters[0].num_particles, 200);
  EXPECT_NEAR(clusters[0].mass, 1.0, 1e-5);
  EXPECT_NEAR(clusters[0].velocity.x, 2.0, 1e-5);
  EXPECT_DOUBLE_EQ(clusters[0].box.width, 120.0);
}

TEST(Clustering, LightOrStrayParticlesNeitherFormNorBridgeClusters) {
  cv::RNG rng(13);
  std::vector<Particle> ps;
  add_group(ps, rng, 200, {60, 120}, 2.0, {0, 0}, 0.45f / 200);
  add_group(ps, rng, 200, {200, 120}, 2.0, {0, 0}, 0.45f / 200);
  // A bridge of low-weight particles between them, and a light group elsewhere.
  for (int x = 60; x <= 200; ++x) ps.push_back({static_cast<float>(x), 120.0f, 0, 0, 1e-7f});
  add_group(ps, rng, 20, {160, 30}, 1.0, {0, 0}, 0.001f / 20);
  ClusterConfig cfg;
  cfg.grow_box = false;
  const auto clusters = cluster_particles(ps, empty_evidence(), cfg);
  ASSERT_EQ(clusters.size(), 2U);
  // Bridge particles that fall into a group's occupied cells belong to it (a dozen at most).
  for (const auto& c : clusters) {
    EXPECT_GE(c.num_particles, 200);
    EXPECT_LE(c.num_particles, 215);
    EXPECT_NEAR(c.mass, 0.45, 1e-4);
    EXPECT_LT(c.box.width, 20.0);
  }
}

TEST(Clustering, DropsBoxesLargerThanMaxArea) {
  cv::Mat d(kSize, CV_32F, cv::Scalar(0));
  d(cv::Rect(10, 10, 300, 220)).setTo(1.0f);  // residue over most of the frame
  cv::RNG rng(17);
  std::vector<Particle> ps;
  add_group(ps, rng, 500, {160, 120}, 40.0, {0, 0}, 1.0f / 500);
  ClusterConfig cfg;
  cfg.max_box_area = 0.5;
  EXPECT_TRUE(cluster_particles(ps, make_evidence(d), cfg).empty());
  cfg.max_box_area = 1.0;
  EXPECT_EQ(cluster_particles(ps, make_evidence(d), cfg).size(), 1U);
}

TEST(Clustering, ReusedClustererGivesTheSameAnswer) {
  cv::Mat d(kSize, CV_32F, cv::Scalar(0));
  d(cv::Rect(100, 80, 40, 30)).setTo(0.5f);
  const auto ev = make_evidence(d);
  cv::RNG rng(19);
  std::vector<Particle> ps;
  add_group(ps, rng, 200, {120, 95}, 2.0, {0, 0}, 1.0f / 200);
  ParticleClusterer clusterer{ClusterConfig{}};
  const auto first = clusterer.cluster(ps, ev);
  for (int i = 0; i < 3; ++i) {
    const auto again = clusterer.cluster(ps, ev);
    ASSERT_EQ(again.size(), first.size());
    EXPECT_EQ(again[0].box, first[0].box);
    EXPECT_EQ(again[0].num_particles, first[0].num_particles);
  }
}

TEST(Clustering, BadConfigNamesTheKey) {
  ClusterConfig c;
  c.cell = 0;
  try {
    ParticleClusterer p(c);
    ADD_FAILURE();
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("cluster.cell"), std::string::npos);
  }
  c = {};
  c.min_cell_weight = -1;
  EXPECT_THROW(ParticleClusterer{c}, ConfigError);
}

TEST(Clustering, FaintObjectsKeepTheirExtentThroughTheRelativeSupport) {
  cv::Mat d(kSize, CV_32F, cv::Scalar(0));
  const cv::Rect object(100, 80, 40, 30);
  d(object).setTo(0.06f);  // fainter than support_threshold (0.08)
  const auto ev = make_evidence(d);
  cv::RNG rng(29);
  std::vector<Particle> ps;
  add_group(ps, rng, 200, {120, 95}, 2.0, {0, 0}, 1.0f / 200);
  ClusterConfig cfg;  // support_relative 0.5: threshold 0.03 here
  const auto relative = cluster_particles(ps, ev, cfg);
  ASSERT_EQ(relative.size(), 1U);
  EXPECT_DOUBLE_EQ(relative[0].box.width, object.width);
  EXPECT_DOUBLE_EQ(relative[0].box.height, object.height);
  cfg.support_relative = 0.0;
  const auto fixed = cluster_particles(ps, ev, cfg);
  ASSERT_EQ(fixed.size(), 1U);
  EXPECT_LT(fixed[0].box.width, 15.0) << "no support above 0.08: the core box";
}

TEST(Clustering, ThinLinesAttachedToAnObjectAreTrimmed) {
  cv::Mat d(kSize, CV_32F, cv::Scalar(0));
  const cv::Rect object(100, 80, 40, 30);
  d(object).setTo(0.5f);
  d(cv::Rect(139, 20, 1, 200)).setTo(0.5f);  // a one-pixel residue line through its edge
  cv::RNG rng(31);
  std::vector<Particle> ps;
  add_group(ps, rng, 200, {120, 95}, 2.0, {0, 0}, 1.0f / 200);
  const auto clusters = cluster_particles(ps, make_evidence(d), ClusterConfig{});
  ASSERT_EQ(clusters.size(), 1U);
  EXPECT_DOUBLE_EQ(clusters[0].box.y, object.y - 0.5);
  EXPECT_DOUBLE_EQ(clusters[0].box.height, object.height);
}

// Beside the band along the border that the previous frame did not see (valid = 0), an
// object's support is cut off; the box must go on to the frame edge there, and only there.
TEST(Clustering, BoxesReachTheFrameEdgeAcrossTheUnseenBand) {
  cv::Mat d(kSize, CV_32F, cv::Scalar(0));
  d(cv::Rect(8, 100, 20, 30)).setTo(0.5f);    // entering on the left: stops at the band
  d(cv::Rect(150, 100, 20, 30)).setTo(0.5f);  // in the middle
  MotionEvidence ev = make_evidence(d);
  ev.valid(cv::Rect(0, 0, 8, kSize.height)).setTo(0);  // the unseen band, 8 px wide
  std::vector<Particle> ps;
  cv::RNG rng(3);
  add_group(ps, rng, 300, {18, 115}, 4.0, {1, 0}, 1.0f / 600);
  add_group(ps, rng, 300, {160, 115}, 4.0, {1, 0}, 1.0f / 600);
  const auto clusters = cluster_particles(ps, ev, ClusterConfig{});
  ASSERT_EQ(clusters.size(), 2u);
  for (const auto& c : clusters) {
    if (c.mean.x < 80) {
      EXPECT_NEAR(c.box.x, -0.5, 1e-9) << "the entering object's box reaches the left edge";
      EXPECT_NEAR(c.box.x + c.box.width, 27.5, 1e-9);
    } else {
      EXPECT_NEAR(c.box.x, 149.5, 1e-9) << "a box away from the band is left alone";
      EXPECT_NEAR(c.box.width, 20.0, 1e-9);
    }
    EXPECT_NEAR(c.box.y, 99.5, 1e-9);
    EXPECT_NEAR(c.box.height, 30.0, 1e-9);
  }
  // With the band seen (valid everywhere), the entering object's box stays its support.
  ev.valid.setTo(255);
  for (const auto& c : cluster_particles(ps, ev, ClusterConfig{})) {
    if (c.mean.x < 80) {
      EXPECT_NEAR(c.box.x, 7.5, 1e-9);
    }
  }
}

// Bodies that move as one piece (motion_region): a weakly textured body on a strongly textured,
// still scene (the ego-motion already removed). The difference lights only the bands its edges
// sweep; the pixels between them move with the body's own shift.
namespace {

struct Body {
  cv::Rect prev;     // where it was in the previous frame
  cv::Point shift;   // its own motion to the current frame
};

// `uniform`: a region grey in both frames (a body's part without texture).
MotionEvidence moving_scene(const std::vector<Body>& bodies, unsigned seed, cv::Rect uniform = {}) {
  const cv::Mat scene = egotrack::test::smooth_texture(kSize, seed, 1.5, 20, 230);
  cv::Mat prev = scene.clone(), cur = scene.clone();
  for (std::size_t i = 0; i < bodies.size(); ++i) {
    const cv::Mat skin = egotrack::test::smooth_texture(bodies[i].prev.size(), seed + 1 + static_cast<unsigned>(i), 3.0,
                                                       125, 150);
    skin.copyTo(prev(bodies[i].prev));
    skin.copyTo(cur(bodies[i].prev + bodies[i].shift));
  }
  prev(uniform).setTo(137);
  cur(uniform).setTo(137);
  cv::Mat d;
  cv::absdiff(cur, prev, d);
  d.convertTo(d, CV_32F, 1.0 / 255);
  cv::threshold(d, d, 0.04, 0, cv::THRESH_TOZERO);  // the compensation's noise floor
  MotionEvidence ev = make_evidence(d);
  ev.current = cur;
  ev.warped_prev = prev;
  return ev;
}

double covered(const cv::Rect2d& box, const cv::Rect& body) { return (box & cv::Rect2d(body)).area() / body.area(); }

}  // namespace

TEST(Clustering, BoxOfABodyMovingAsOnePieceCoversItWhereTheParticlesSitOnOneEdge) {
  const Body body{{100, 100, 90, 40}, {4, 0}};
  const auto ev = moving_scene({body}, 41);
  const cv::Rect now = body.prev + body.shift;
  cv::RNG rng(43);
  std::vector<Particle> ps;
  add_group(ps, rng, 300, {now.x + now.width - 2.0, now.y + 20.0}, 2.5, {4, 0}, 1.0f / 300);  // the leading edge
  ClusterConfig cfg;
  const auto grown = cluster_particles(ps, ev, cfg);
  ASSERT_EQ(grown.size(), 1U);
  EXPECT_GE(covered(grown[0].box, now), 0.8);
  EXPECT_LE(grown[0].box.area(), 1.25 * now.area()) << "the still scene around it stays out";
  cfg.motion_region = false;  // the difference's support alone: the swept band at the edge
  const auto edge = cluster_particles(ps, ev, cfg);
  ASSERT_EQ(edge.size(), 1U);
  EXPECT_LT(covered(edge[0].box, now), 0.5);
}

TEST(Clustering, TwoClustersOnOneBodyMovingAsOnePieceMerge) {
  const Body body{{60, 90, 160, 50}, {-5, 2}};
  const auto ev = moving_scene({body}, 47);
  const cv::Rect now = body.prev + body.shift;
  cv::RNG rng(53);
  std::vector<Particle> ps;  // one cloud on each end, 150 px apart
  add_group(ps, rng, 200, {now.x + 3.0, now.y + 25.0}, 2.5, {-4, 1}, 1.0f / 400);
  add_group(ps, rng, 200, {now.x + now.width - 4.0, now.y + 25.0}, 2.5, {-5, 3}, 1.0f / 400);
  ClusterConfig cfg;
  const auto merged = cluster_particles(ps, ev, cfg);
  ASSERT_EQ(merged.size(), 1U);
  EXPECT_EQ(merged[0].num_particles, 400);
  EXPECT_GE(covered(merged[0].box, now), 0.9);
  cfg.motion_region = false;
  EXPECT_EQ(cluster_particles(ps, ev, cfg).size(), 2U) << "the two edges' supports alone do not meet";
}

// An L-shaped body (a bear's legs below, its back above) whose corner is uniform: no
// difference and no texture for the own-shift test there, so the two clusters' supports stop
// short of each other; their grown boxes overlap and they shift alike, so they are one body.
// With a different shift they stay two, and without merge_overlapping too.
TEST(Clustering, OverlappingClustersThatShiftAlikeMerge) {
  for (const auto& [shift_b, merge, expected] : {std::tuple{cv::Point(4, 0), true, 1U},
                                                 std::tuple{cv::Point(4, 0), false, 2U},
                                                 std::tuple{cv::Point(-4, 0), true, 2U}}) {
    const Body a{{60, 100, 70, 50}, {4, 0}}, b{{110, 60, 80, 50}, shift_b};
    const MotionEvidence ev = moving_scene({a, b}, 71, cv::Rect(100, 94, 40, 24));
    const cv::Rect na = a.prev + a.shift, nb = b.prev + b.shift;
    cv::RNG rng(73);
    std::vector<Particle> ps;
    add_group(ps, rng, 200, {na.x + 20.0, na.y + 35.0}, 4.0, cv::Point2f(a.shift), 1.0f / 400);
    add_group(ps, rng, 200, {nb.x + nb.width - 20.0, nb.y + 15.0}, 4.0, cv::Point2f(shift_b), 1.0f / 400);
    ClusterConfig cfg;
    cfg.merge_overlapping = merge;
    const auto clusters = cluster_particles(ps, ev, cfg);
    ASSERT_EQ(clusters.size(), expected) << "shift " << shift_b << " merge " << merge;
    if (expected == 1U) {
      EXPECT_GE(covered(clusters[0].box, na | nb), 0.9);
    }
  }
}

// The camel case in one frame: a body whose middle and back are uniform (no difference, no
// texture to shift) leaves behind it only the band it uncovered, which no shift of its own
// explains; the previous frame shows the body there, so the band joins the body's cluster
// (join_traces), carried by its shift to the body's back. Residue beside it that the previous
// frame does not explain so (new texture in the current frame only) stays its own cluster.
TEST(Clustering, TheBandABodyUncoveredJoinsIt) {
  const Body body{{100, 100, 100, 40}, {4, 0}};
  const cv::Rect now = body.prev + body.shift;
  MotionEvidence ev = moving_scene({body}, 83, cv::Rect(now.x + 3, now.y, 50, now.height));
  // Residue: 24x24 px of fresh texture in the current frame only, 10 px below the body.
  const cv::Rect residue(now.x - 6, now.y + now.height + 10, 24, 24);
  cv::Mat cur = ev.current.clone();
  egotrack::test::smooth_texture(residue.size(), 89, 1.5, 20, 230).copyTo(cur(residue));
  ev.current = cur;
  cv::Mat d;
  cv::absdiff(ev.current, ev.warped_prev, d);
  d.convertTo(d, CV_32F, 1.0 / 255);
  cv::threshold(d, d, 0.04, 0, cv::THRESH_TOZERO);
  const MotionEvidence full = make_evidence(d);
  ev.diff = full.diff;
  ev.integral = full.integral;
  cv::RNG rng(97);
  std::vector<Particle> ps;
  add_group(ps, rng, 200, {now.x + now.width - 3.0, now.y + 20.0}, 2.5, {4, 0}, 1.0f / 600);  // leading edge
  add_group(ps, rng, 200, {body.prev.x + 1.5, now.y + 20.0}, 1.5, {0, 0}, 1.0f / 600);        // the band
  add_group(ps, rng, 200, {residue.x + 12.0, residue.y + 12.0}, 3.0, {0, 0}, 1.0f / 600);     // residue
  ClusterConfig cfg;
  const auto joined = cluster_particles(ps, ev, cfg);
  ASSERT_EQ(joined.size(), 2U);
  const Cluster& on_body = joined[0].mean.y < now.y + now.height ? joined[0] : joined[1];
  const Cluster& other = &on_body == &joined[0] ? joined[1] : joined[0];
  EXPECT_GE(covered(on_body.box, now), 0.9);
  EXPECT_GE(on_body.box.x, body.prev.x + 1.0) << "carried by the shift, the band does not reach behind the body";
  EXPECT_LT(covered(other.box, now), 0.05) << "the residue stays out";
  EXPECT_GE(covered(other.box, residue), 0.8);
  cfg.join_traces = false;
  EXPECT_EQ(cluster_particles(ps, ev, cfg).size(), 3U) << "without it the band is a cluster of its own";
}

// Fur at a small size: a body whose texture moves but whose frame-to-frame residual is only
// about twice the noise. Built so that every 5x5 patch decides the same way: the body is a
// grating of 5 px stripes (135 -+ 19) moving 5 px, so the scene's residual on it is 38 grey
// levels everywhere; "noise" is a +-20 checkerboard on the current frame, so the residual
// under the body's own shift is 20 everywhere and the frame's median residual (the static
// scene's) is 20. The ratio test asks 20 < 0.5 x 38-ish: no patch passes. The significance
// test asks a difference of 3 x 4.26 x 20 / 0.674 = 380 over 25 pixels; the patches have
// 430-470: every one passes. The difference evidence is dark inside (its floor is above 38).
TEST(Clustering, WeaklyTexturedBodyFillsByTheSignificanceOfItsResidual) {
  const cv::Rect prev_body(100, 90, 110, 50);
  const cv::Point s(5, 0);
  const cv::Rect now = prev_body + s;
  const cv::Mat scene = egotrack::test::smooth_texture(kSize, 101, 1.5, 30, 100);
  cv::Mat fur(prev_body.size(), CV_8U);
  for (int x = 0; x < fur.cols; ++x) fur.col(x).setTo((x / 5) % 2 == 0 ? 116 : 154);
  cv::Mat prev = scene.clone(), clean = scene.clone();
  fur.copyTo(prev(prev_body));
  fur.copyTo(clean(now));
  cv::Mat cur = clean.clone();
  for (int y = 0; y < cur.rows; ++y) {
    for (int x = 0; x < cur.cols; ++x) cur.at<std::uint8_t>(y, x) = cv::saturate_cast<std::uint8_t>(cur.at<std::uint8_t>(y, x) + ((x + y) % 2 == 0 ? 20 : -20));
  }
  cv::Mat d;
  cv::absdiff(clean, prev, d);
  d.convertTo(d, CV_32F, 1.0 / 255);
  cv::threshold(d, d, 0.2, 0, cv::THRESH_TOZERO);  // a noise floor above the grating's 38 levels
  MotionEvidence ev = make_evidence(d);
  ev.current = cur;
  ev.warped_prev = prev;
  cv::RNG rng(109);
  std::vector<Particle> ps;
  add_group(ps, rng, 300, {now.x + now.width - 3.0, now.y + 25.0}, 2.5, cv::Point2f(s), 1.0f / 300);
  ClusterConfig cfg;
  ASSERT_EQ(cfg.motion_significance, 3.0);
  cfg.motion_search = 0;  // stripes fit any vertical shift (the aperture problem): the particles' velocity only
  const auto filled = cluster_particles(ps, ev, cfg);
  ASSERT_EQ(filled.size(), 1U);
  EXPECT_TRUE(filled[0].shift_measured);
  EXPECT_GE(covered(filled[0].box, now), 0.9);
  EXPECT_LE(filled[0].box.area(), 1.15 * now.area()) << "the still scene around it stays out";
  cfg.motion_significance = 0.0;
  const auto ratio_only = cluster_particles(ps, ev, cfg);
  ASSERT_EQ(ratio_only.size(), 1U);
  EXPECT_LT(covered(ratio_only[0].box, now), 0.3);
}

TEST(Clustering, NearbySeparateBodiesDoNotMerge) {
  cv::RNG rng(59);
  ClusterConfig cfg;
  // The same own motion with 12 px of still scene between them; then opposite motions, 1 px
  // apart (their swept bands are within the flood's reach: the difference alone joins them).
  for (const auto& [a, b] : {std::pair{Body{{60, 100, 70, 40}, {4, 0}}, Body{{142, 100, 70, 40}, {4, 0}}},
                             std::pair{Body{{60, 100, 70, 40}, {4, 0}}, Body{{139, 100, 70, 40}, {-4, 0}}}}) {
    const auto ev = moving_scene({a, b}, 61);
    const cv::Rect na = a.prev + a.shift, nb = b.prev + b.shift;
    std::vector<Particle> ps;
    add_group(ps, rng, 200, {na.x + na.width / 2.0, na.y + 20.0}, 6.0, cv::Point2f(a.shift), 1.0f / 400);
    add_group(ps, rng, 200, {nb.x + nb.width / 2.0, nb.y + 20.0}, 6.0, cv::Point2f(b.shift), 1.0f / 400);
    const auto clusters = cluster_particles(ps, ev, cfg);
    ASSERT_EQ(clusters.size(), 2U) << "bodies " << na << " and " << nb;
    for (const auto& c : clusters) {
      const cv::Rect& own = c.mean.x < 138 ? na : nb;
      const cv::Rect& other = c.mean.x < 138 ? nb : na;
      EXPECT_GE(covered(c.box, own), 0.85) << own;
      EXPECT_LT(covered(c.box, other), 0.1) << own;
    }
  }
}

// At a step, a camera that follows its subject keeps it in place in the image while the scene
// pans by the whole step: its own shift (against the compensated previous frame) is minus the
// pan, beyond the search around the fresh particles' velocity (0). Given the camera's motion,
// the clusterer also searches around "still in the image".
TEST(Clustering, AtAStepTheOwnShiftIsFoundWhereTheCameraFollowsTheBody) {
  const std::array<double, 6> translation{1, 0, 40, 0, 1, 0};  // prev -> cur: the scene moves 40 px right
  const Warp pan = make_warp(WarpModelKind::Affine, translation, kSize);
  const Body body{{150, 100, 60, 40}, {-40, 0}};  // where it was, in compensated coordinates
  const auto ev = moving_scene({body}, 61);
  const cv::Rect now = body.prev + body.shift;
  cv::RNG rng(67);
  std::vector<Particle> ps;
  add_group(ps, rng, 300, {now.x + 30.0, now.y + 20.0}, 6.0, {0, 0}, 1.0f / 300);
  ClusterConfig cfg;
  ParticleClusterer step6(cfg, 6);  // searches +-18 px around the particles' velocity
  const auto without = step6.cluster(ps, ev);
  ASSERT_FALSE(without.empty());
  EXPECT_FALSE(without[0].shift_measured && std::abs(without[0].shift.x + 40) <= 1);
  step6.set_camera_motion(pan);
  const auto with = step6.cluster(ps, ev);
  ASSERT_FALSE(with.empty());
  ASSERT_TRUE(with[0].shift_measured);
  EXPECT_NEAR(with[0].shift.x, -40, 1);
  EXPECT_NEAR(with[0].shift.y, 0, 1);
  // At step 1 the camera's motion is not used (the particles' velocity is learnt there).
  ParticleClusterer step1(cfg, 1);
  step1.set_camera_motion(pan);
  const auto one = step1.cluster(ps, ev);
  ASSERT_FALSE(one.empty());
  EXPECT_FALSE(one[0].shift_measured && std::abs(one[0].shift.x + 40) <= 1);
}

// At a step a body moves farther than half its size: where it was and no longer is (the
// ghost), the own shift compares the background with unrelated background and no shift
// compares it with the body, both wrong; either passes the motion test by chance (here the
// significance test: a static scene's median residual is 0, its margin 9.5 on 25 pixels). The
// difference evidence is the body's only (ghost suppression removed where it was), but the
// pixels labelled moving there grew the box over the object and where it was. The shift's
// source shows the still background in both frames there and is refused.
TEST(Clustering, AtAStepWhereTheBodyWasDoesNotMoveWithIt) {
  const Body body{{100, 100, 30, 30}, {20, 0}};
  MotionEvidence ev = moving_scene({body}, 113);
  const cv::Rect now = body.prev + body.shift;
  cv::Mat d = cv::Mat::zeros(kSize, CV_32F);
  cv::Mat full;
  cv::absdiff(ev.current, ev.warped_prev, full);
  full(now).convertTo(d(now), CV_32F, 1.0 / 255);
  const MotionEvidence only_body = make_evidence(d);
  ev.diff = only_body.diff;
  ev.integral = only_body.integral;
  cv::RNG rng(127);
  std::vector<Particle> ps;
  add_group(ps, rng, 300, {now.x + 15.0, now.y + 15.0}, 4.0, {20, 0}, 1.0f / 300);
  ClusterConfig cfg;
  ParticleClusterer step6(cfg, 6);
  const auto clusters = step6.cluster(ps, ev);
  ASSERT_EQ(clusters.size(), 1U);
  ASSERT_TRUE(clusters[0].shift_measured);
  EXPECT_NEAR(clusters[0].shift.x, 20, 1);
  EXPECT_GE(covered(clusters[0].box, now), 0.9);
  EXPECT_GE(clusters[0].box.x, now.x - 3.0) << "where the body was stays out";
  EXPECT_LE(clusters[0].box.area(), 1.25 * now.area());
}

namespace {

// Particles spread uniformly over `r` (the particle cloud of a lit object).
void cover(std::vector<Particle>& out, cv::RNG& rng, const cv::Rect& r, int n, float weight) {
  for (int i = 0; i < n; ++i) {
    out.push_back({static_cast<float>(rng.uniform(r.x, r.x + r.width - 1)),
                   static_cast<float>(rng.uniform(r.y, r.y + r.height - 1)), 0, 0, weight});
  }
}

}  // namespace

// Two walkers side by side, their images touching, one 1.2 m behind the other (stereo: the
// evidence carries the disparity, f B / Z). At different depths they are two; at one depth, or
// with depth_split off, one. A body receding smoothly in depth (a car along the street) stays one.
TEST(Clustering, ObjectsAtDifferentDepthsStayApartWhereTheirImagesTouch) {
  cv::Mat d(kSize, CV_32F, cv::Scalar(0));
  const cv::Rect near(100, 80, 22, 60), far(122, 84, 20, 56);  // a grid cell holds both
  d(near).setTo(0.6f);
  d(far).setTo(0.6f);
  auto ev = make_evidence(d);
  ev.disparity = cv::Mat(kSize, CV_32F, cv::Scalar(3.0f));  // the far background
  ev.disparity(near).setTo(15.0f);                           // 5 m at f B = 75 px m
  ev.disparity(far).setTo(12.0f);                            // 6.25 m
  cv::RNG rng(21);
  std::vector<Particle> ps;
  cover(ps, rng, near, 150, 1.0f / 300);
  cover(ps, rng, far, 150, 1.0f / 300);

  auto two = cluster_particles(ps, ev, ClusterConfig{});
  ASSERT_EQ(two.size(), 2U);
  std::sort(two.begin(), two.end(), [](const Cluster& a, const Cluster& b) { return a.box.x < b.box.x; });
  EXPECT_DOUBLE_EQ(two[0].box.x, near.x - 0.5);
  EXPECT_DOUBLE_EQ(two[0].box.width, near.width);
  EXPECT_DOUBLE_EQ(two[1].box.x, far.x - 0.5);
  EXPECT_DOUBLE_EQ(two[1].box.width, far.width);
  EXPECT_DOUBLE_EQ(two[1].box.y, far.y - 0.5);

  ClusterConfig off;
  off.depth_split = 0;
  const auto merged = cluster_particles(ps, ev, off);
  ASSERT_EQ(merged.size(), 1U);
  EXPECT_DOUBLE_EQ(merged[0].box.width, near.width + far.width);

  auto same = ev;
  same.disparity = ev.disparity.clone();
  same.disparity(far).setTo(15.0f);
  ASSERT_EQ(cluster_particles(ps, same, ClusterConfig{}).size(), 1U);

  // One long body whose disparity falls smoothly from 15 to 9 px along it: no step anywhere.
  cv::Mat d2(kSize, CV_32F, cv::Scalar(0));
  const cv::Rect car(60, 100, 120, 30);
  d2(car).setTo(0.6f);
  auto ramp = make_evidence(d2);
  ramp.disparity = cv::Mat(kSize, CV_32F, cv::Scalar(3.0f));
  for (int x = car.x; x < car.x + car.width; ++x) {
    ramp.disparity(cv::Rect(x, car.y, 1, car.height)).setTo(15.0f - 6.0f * static_cast<float>(x - car.x) / car.width);
  }
  std::vector<Particle> on_car;
  cover(on_car, rng, car, 300, 1.0f / 300);
  const auto one = cluster_particles(on_car, ramp, ClusterConfig{});
  ASSERT_EQ(one.size(), 1U);
  EXPECT_DOUBLE_EQ(one[0].box.width, car.width);
}
