// Synthetic generator: determinism, exact ego-motion truth, ground-truth boxes, entering and
// leaving objects, real perspective for the forward camera.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <iterator>
#include <map>
#include <set>
#include <tuple>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "egotrack/core/error.hpp"
#include "egotrack/evaluation/metrics.hpp"
#include "egotrack/io/frame_sequence.hpp"
#include "egotrack/io/ego_csv.hpp"
#include "egotrack/io/mot.hpp"
#include "egotrack/synthetic/planar_scene.hpp"
#include "test_support.hpp"

using namespace egotrack;

namespace {

SynthConfig config(CameraMotion camera, unsigned seed = 1) {
  SynthConfig c;
  c.camera = camera;
  c.seed = seed;
  return c;
}

// Sequences are generated once per (camera, seed, noise, objects) and shared by the tests, to
// keep this executable fast.
const SynthSequence& cached(CameraMotion camera, unsigned seed, bool noise = true, int objects = 3) {
  static std::map<std::tuple<int, unsigned, bool, int>, SynthSequence> cache;
  const auto key = std::make_tuple(static_cast<int>(camera), seed, noise, objects);
  auto it = cache.find(key);
  if (it == cache.end()) {
    SynthConfig c = config(camera, seed);
    if (!noise) c.noise_sigma = 0;
    c.objects = objects;
    it = cache.emplace(key, generate_synthetic(c)).first;
  }
  return it->second;
}

const CameraMotion kAllMotions[] = {CameraMotion::Pan,   CameraMotion::Zoom,    CameraMotion::Rotate,
                                    CameraMotion::Shake, CameraMotion::Forward, CameraMotion::Mixed};

bool same_bytes(const cv::Mat& a, const cv::Mat& b) {
  return a.size() == b.size() && a.type() == b.type() && cv::norm(a, b, cv::NORM_INF) == 0;
}

// Mask (255) of pixels inside any ground-truth box of `frame`, grown by `grow` px.
cv::Mat box_mask(const SynthSequence& s, int frame, int grow) {
  cv::Mat m = cv::Mat::zeros(s.config.size, CV_8U);
  for (const auto& r : s.ground_truth) {
    if (r.frame != frame) continue;
    const cv::Rect b(static_cast<int>(std::floor(r.box.x)) - grow, static_cast<int>(std::floor(r.box.y)) - grow,
                     static_cast<int>(std::ceil(r.box.width)) + 2 * grow,
                     static_cast<int>(std::ceil(r.box.height)) + 2 * grow);
    m(b & cv::Rect(0, 0, m.cols, m.rows)).setTo(255);
  }
  return m;
}

}  // namespace

TEST(Synth, CameraMotionNamesRoundTrip) {
  for (auto m : kAllMotions) EXPECT_EQ(parse_enum<CameraMotion>(to_string(m)), m);
  EXPECT_THROW((void)parse_enum<CameraMotion>("dolly"), ConfigError);
}

TEST(Synth, BadConfigThrowsNamingTheKey) {
  SynthConfig c;
  c.frames = 1;
  try {
    (void)generate_synthetic(c);
    FAIL() << "no ConfigError";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("synth.frames"), std::string::npos) << e.what();
  }
  c = SynthConfig{};
  c.size = {8, 240};
  EXPECT_THROW((void)generate_synthetic(c), ConfigError);
  c = SynthConfig{};
  c.object_size_min = 0.3;
  c.object_size_max = 0.1;
  EXPECT_THROW((void)generate_synthetic(c), ConfigError);
  c = SynthConfig{};
  c.objects = -1;
  EXPECT_THROW((void)generate_synthetic(c), ConfigError);
}

TEST(Synth, ShapesAndIndices) {
  const auto s = generate_synthetic(SynthConfig{});
  ASSERT_EQ(s.frames.size(), 60u);
  ASSERT_EQ(s.ego_truth.size(), 59u);
  for (std::size_t i = 0; i < s.frames.size(); ++i) {
    const auto& f = s.frames[i];
    EXPECT_EQ(f.index, static_cast<int>(i) + 1);
    EXPECT_EQ(f.color.type(), CV_8UC3);
    EXPECT_EQ(f.gray.type(), CV_8UC1);
    EXPECT_EQ(f.color.size(), cv::Size(320, 240));
    EXPECT_EQ(f.gray.size(), cv::Size(320, 240));
  }
  std::set<int> ids;
  for (const auto& r : s.ground_truth) {
    ids.insert(r.id);
    EXPECT_GE(r.frame, 1);
    EXPECT_LE(r.frame, 60);
    EXPECT_GE(r.box.x, 0);
    EXPECT_GE(r.box.y, 0);
    EXPECT_LE(r.box.x + r.box.width, 320);
    EXPECT_LE(r.box.y + r.box.height, 240);
    EXPECT_TRUE(r.confidence == 1.0 || r.confidence == 0.0) << r.confidence;  // considered or ignore
    EXPECT_EQ(r.object_class, 1);
  }
  EXPECT_EQ(ids, (std::set<int>{1, 2, 3}));
  EXPECT_TRUE(std::is_sorted(s.ground_truth.begin(), s.ground_truth.end(), [](const auto& a, const auto& b) {
    return a.frame != b.frame ? a.frame < b.frame : a.id < b.id;
  }));
}

TEST(Synth, DeterministicForASeedDifferentForAnother) {
  for (auto m : {CameraMotion::Mixed, CameraMotion::Forward}) {
    SynthConfig c = config(m, 7);
    c.frames = 12;
    const auto a = generate_synthetic(c);
    const auto b = generate_synthetic(c);
    c.seed = 8;
    const auto d = generate_synthetic(c);
    ASSERT_EQ(a.frames.size(), b.frames.size());
    for (std::size_t i = 0; i < a.frames.size(); ++i) {
      EXPECT_TRUE(same_bytes(a.frames[i].color, b.frames[i].color)) << i;
      EXPECT_TRUE(same_bytes(a.frames[i].gray, b.frames[i].gray)) << i;
    }
    ASSERT_EQ(a.ground_truth.size(), b.ground_truth.size());
    for (std::size_t i = 0; i < a.ground_truth.size(); ++i) EXPECT_EQ(a.ground_truth[i].box, b.ground_truth[i].box);
    for (std::size_t i = 0; i < a.ego_truth.size(); ++i) EXPECT_EQ(a.ego_truth[i].params, b.ego_truth[i].params);
    EXPECT_GT(cv::norm(a.frames[0].gray, d.frames[0].gray, cv::NORM_L1) / a.frames[0].gray.total(), 10.0);
  }
}

TEST(Synth, WarpMapAgreesWithMatrix) {
  for (auto m : kAllMotions) {
    const auto& s = cached(m, 1);
    for (const auto& w : s.ego_truth) {
      EXPECT_EQ(w.model, m == CameraMotion::Forward ? WarpModelKind::Homography : WarpModelKind::Similarity);
      for (cv::Point2d p : {cv::Point2d(0, 0), cv::Point2d(319, 0), cv::Point2d(160, 120), cv::Point2d(0, 239)}) {
        const cv::Vec3d q = w.H_cur_prev * cv::Vec3d(p.x, p.y, 1);
        const cv::Point2d a = w.map(p);
        EXPECT_NEAR(a.x, q[0] / q[2], 1e-9);
        EXPECT_NEAR(a.y, q[1] / q[2], 1e-9);
      }
    }
  }
}

// Per-frame motion is realistic for 320x240: translation of the frame centre <= ~5 px,
// rotation <= 1 degree, zoom <= 2%; and the camera does move.
TEST(Synth, PerFrameMotionIsRealistic) {
  for (auto m : kAllMotions) {
    const auto& s = cached(m, 3);
    double total = 0;
    for (const auto& w : s.ego_truth) {
      const cv::Point2d c(159.5, 119.5);
      const cv::Point2d d = w.map(c) - c;
      EXPECT_LT(std::hypot(d.x, d.y), 6.0) << to_string(m);
      total += std::hypot(d.x, d.y);
      // Local linear part at the centre: rotation and scale.
      const cv::Point2d ex = w.map(c + cv::Point2d(1, 0)) - w.map(c);
      const cv::Point2d ey = w.map(c + cv::Point2d(0, 1)) - w.map(c);
      const double scale = std::sqrt(std::abs(ex.x * ey.y - ex.y * ey.x));
      const double angle = std::atan2(ex.y, ex.x) * 180 / CV_PI;
      EXPECT_LT(std::abs(scale - 1), 0.02) << to_string(m);
      EXPECT_LT(std::abs(angle), 1.0) << to_string(m);
    }
    EXPECT_GT(total, 10.0) << to_string(m) << " camera hardly moves";
  }
}

// The truth is correct: frame i warped by ego_truth[i] matches frame i+1 on the background
// away from the objects. With default noise (sigma 1.5) the expected mean |diff| of two noisy
// frames alone is ~1.5-1.7 grey levels.
TEST(Synth, EgoTruthAlignsBackground) {
  for (auto m : kAllMotions) {
    const auto& s = cached(m, 2);
    double worst = 0, sum_mad = 0, sum_raw = 0;
    cv::Mat warped, valid, diff, raw;
    for (std::size_t i = 0; i + 1 < s.frames.size(); ++i) {
      const cv::Mat H(s.ego_truth[i].H_cur_prev);
      cv::warpPerspective(s.frames[i].gray, warped, H, s.config.size, cv::INTER_LINEAR, cv::BORDER_CONSTANT);
      cv::warpPerspective(cv::Mat(s.config.size, CV_8U, cv::Scalar(255)), valid, H, s.config.size, cv::INTER_NEAREST,
                          cv::BORDER_CONSTANT);
      cv::erode(valid, valid, cv::Mat(), cv::Point(-1, -1), 2);
      const int f0 = s.frames[i].index, f1 = s.frames[i + 1].index;
      // Boxes of every row, ignore rows too: objects less than 30% in view are there.
      cv::Mat objects = box_mask(s, f0, 3) | box_mask(s, f1, 3);
      valid.setTo(0, objects);
      cv::absdiff(warped, s.frames[i + 1].gray, diff);
      const double mad = cv::mean(diff, valid)[0];
      worst = std::max(worst, mad);
      cv::absdiff(s.frames[i].gray, s.frames[i + 1].gray, raw);
      sum_mad += mad;
      sum_raw += cv::mean(raw, valid)[0];
    }
    // The identity is clearly worse: the truth is not trivially satisfied.
    EXPECT_GT(sum_raw, 2.0 * sum_mad) << to_string(m);
    EXPECT_LT(worst, 3.0) << to_string(m);
    RecordProperty(std::string("worst_mad_") + std::string(to_string(m)), std::to_string(worst));
  }
}

// The ground-truth boxes are where the objects are: the difference to the background-only
// rendering (same seed, no objects, no noise) lies inside them, and each box holds object.
TEST(Synth, GroundTruthBoxesHoldTheObjects) {
  for (auto m : kAllMotions) {
    const auto& with = cached(m, 4, false);
    const auto& without = cached(m, 4, false, 0);
    ASSERT_TRUE(without.ground_truth.empty());
    double changed = 0;
    cv::Mat diff, labels, stats, centroids;
    for (std::size_t i = 0; i < with.frames.size(); ++i) {
      cv::absdiff(with.frames[i].gray, without.frames[i].gray, diff);
      cv::Mat moved = diff > 0;
      // Boxes bound the pixels an object covers at least half; the anti-aliased fringe of a
      // rotated corner can reach 2 px beyond.
      const cv::Mat inside = box_mask(with, with.frames[i].index, 2);
      changed += cv::countNonZero(moved);
      // Outside the boxes (ignore rows included) only the anti-aliased fringe of an object
      // whose mask covers no pixel at least half may show: a thin blob on the frame edge.
      const cv::Mat outside = moved & ~inside;
      const int blobs = cv::connectedComponentsWithStats(outside, labels, stats, centroids, 8);
      for (int b = 1; b < blobs; ++b) {
        const int x = stats.at<int>(b, cv::CC_STAT_LEFT), y = stats.at<int>(b, cv::CC_STAT_TOP);
        const int w = stats.at<int>(b, cv::CC_STAT_WIDTH), h = stats.at<int>(b, cv::CC_STAT_HEIGHT);
        EXPECT_TRUE(x == 0 || y == 0 || x + w == diff.cols || y + h == diff.rows)
            << to_string(m) << " frame " << i + 1 << ": changed pixels outside the boxes at " << x << "," << y << " size " << w << "x" << h;
        EXPECT_LE(std::min(w, h), 2) << to_string(m) << " frame " << i + 1 << ": an object outside every box at " << x
                                     << "," << y << " size " << w << "x" << h;
      }
      for (const auto& r : with.ground_truth) {
        if (r.frame != with.frames[i].index) continue;
        const cv::Rect b = cv::Rect(r.box) & cv::Rect(0, 0, diff.cols, diff.rows);
        // At least half of the box's pixels show the object (ellipses fill pi/4 of theirs).
        EXPECT_GT(cv::countNonZero(moved(b)), 0.5 * b.area()) << to_string(m) << " frame " << r.frame << " id " << r.id;
      }
    }
    ASSERT_GT(changed, 0);
  }
}

TEST(Synth, ObjectsEnterAndLeave) {
  for (auto m : kAllMotions) {
    for (unsigned seed : {1u, 2u, 3u}) {
      const auto& s = cached(m, seed);
      std::map<int, std::pair<int, int>> span;  // id -> first, last frame considered (conf 1)
      for (const auto& r : s.ground_truth) {
        // Object images stay near the configured size range even under zoom / forward motion.
        EXPECT_LE(std::max(r.box.width, r.box.height), 1.3 * s.config.object_size_max * s.config.size.width + 2)
            << to_string(m) << " seed " << seed << " frame " << r.frame << " id " << r.id;
        if (r.confidence == 0.0) continue;
        auto [it, fresh] = span.try_emplace(r.id, r.frame, r.frame);
        if (!fresh) it->second.second = std::max(it->second.second, r.frame);
      }
      EXPECT_EQ(span.size(), 3u) << to_string(m) << " seed " << seed;
      bool enters = false, leaves = false;
      for (const auto& [id, fl] : span) {
        enters |= fl.first > 1;
        leaves |= fl.second < s.config.frames;
      }
      EXPECT_TRUE(enters) << to_string(m) << " seed " << seed;
      EXPECT_TRUE(leaves) << to_string(m) << " seed " << seed;
    }
  }
}

// Forward motion towards a slanted plane: the best affine fit of the true homography errs by
// more than 0.5 px somewhere over the frame.
// Objects less than 30% in view are ignore rows (conf 0), not missing: ignore rows are cut
// by the frame edge, and an object that comes into view (or goes out of it) passes through
// them: its considered rows are bracketed by ignore rows.
TEST(Synth, IgnoreRowsCoverObjectsMostlyOutOfView) {
  int transitions = 0, through_ignore = 0, ignore_rows = 0;
  for (auto m : kAllMotions) {
    for (unsigned seed : {1u, 2u, 3u}) {
      const auto& s = cached(m, seed);
      std::map<std::pair<int, int>, double> conf;  // (id, frame) -> confidence
      for (const auto& r : s.ground_truth) {
        conf[{r.id, r.frame}] = r.confidence;
        if (r.confidence != 0.0) continue;
        ++ignore_rows;
        const cv::Rect2d& b = r.box;
        EXPECT_TRUE(b.x <= 0 || b.y <= 0 || b.x + b.width >= s.config.size.width ||
                    b.y + b.height >= s.config.size.height)
            << to_string(m) << " seed " << seed << " frame " << r.frame << " id " << r.id << ": ignore row inside the frame";
      }
      // Each change from "no row" to "considered" (either way in time) within the sequence.
      for (const auto& [key, c] : conf) {
        if (c == 0.0) continue;
        for (int step : {-1, 1}) {
          const int f = key.second + step;
          if (f < 1 || f > s.config.frames) continue;
          const auto it = conf.find({key.first, f});
          if (it != conf.end() && it->second != 0.0) continue;  // still considered
          ++transitions;
          through_ignore += it != conf.end() ? 1 : 0;
        }
      }
    }
  }
  std::printf("%d ignore rows; %d of %d entries / exits of view pass through an ignore row\n", ignore_rows,
              through_ignore, transitions);
  EXPECT_GT(transitions, 20);
  // An object moves a few pixels a frame, so it spends a frame or more below 30% in view
  // (an exit may skip it when a sliver covers no pixel at least half).
  EXPECT_GE(through_ignore, 0.9 * transitions);
}

// A perfect detector, the blobs of pixels the objects change (against the same seed rendered
// without objects), scores TPR 1 and FDR 0 against the ground truth: a detection of an object
// entering the frame is not a false one (before the ignore rows it was).
TEST(Synth, ChangedPixelBlobsScoreAsPerfectDetections) {
  for (auto m : {CameraMotion::Mixed, CameraMotion::Zoom, CameraMotion::Rotate}) {
    const auto& with = cached(m, 4, false);
    const auto& without = cached(m, 4, false, 0);
    std::vector<BoxRecord> found;
    cv::Mat diff, labels, stats, centroids;
    for (std::size_t i = 0; i < with.frames.size(); ++i) {
      cv::absdiff(with.frames[i].gray, without.frames[i].gray, diff);
      const int n = cv::connectedComponentsWithStats(diff > 0, labels, stats, centroids, 8);
      for (int b = 1; b < n; ++b) {
        if (stats.at<int>(b, cv::CC_STAT_AREA) < 40) continue;  // the detector's min_pixels
        found.push_back(BoxRecord{with.frames[i].index, -1,
                                  cv::Rect2d(stats.at<int>(b, cv::CC_STAT_LEFT), stats.at<int>(b, cv::CC_STAT_TOP),
                                             stats.at<int>(b, cv::CC_STAT_WIDTH), stats.at<int>(b, cv::CC_STAT_HEIGHT)),
                                  1.0, -1});
      }
    }
    const auto report = evaluate(with.ground_truth, found);
    EXPECT_GT(report.ignored_gt, 0) << to_string(m);
    EXPECT_EQ(report.objects.n_fp, 0) << to_string(m);
    EXPECT_DOUBLE_EQ(report.objects.tpr, 1.0) << to_string(m);
    // (Not the IoU-matched precision: a blob of changed pixels includes the object's
    // anti-aliased fringe, which for a 2-px sliver at the border is IoU < 0.5 with its row.)
  }
}

TEST(Synth, ForwardHasRealPerspective) {
  const auto& s = cached(CameraMotion::Forward, 1);
  std::vector<cv::Point2f> src, dst;
  double worst_min = 1e9;
  for (const auto& w : s.ego_truth) {
    src.clear();
    dst.clear();
    for (int y = 0; y <= 240; y += 20) {
      for (int x = 0; x <= 320; x += 20) {
        src.emplace_back(static_cast<float>(x), static_cast<float>(y));
        const cv::Point2d q = w.map({double(x), double(y)});
        dst.emplace_back(static_cast<float>(q.x), static_cast<float>(q.y));
      }
    }
    // Least-squares affine fit (no RANSAC: every point is exact).
    cv::Mat A(static_cast<int>(src.size()) * 2, 6, CV_64F, cv::Scalar(0)), b(A.rows, 1, CV_64F);
    for (int i = 0; i < static_cast<int>(src.size()); ++i) {
      A.at<double>(2 * i, 0) = src[i].x; A.at<double>(2 * i, 1) = src[i].y; A.at<double>(2 * i, 2) = 1;
      A.at<double>(2 * i + 1, 3) = src[i].x; A.at<double>(2 * i + 1, 4) = src[i].y; A.at<double>(2 * i + 1, 5) = 1;
      b.at<double>(2 * i) = dst[i].x;
      b.at<double>(2 * i + 1) = dst[i].y;
    }
    cv::Mat p;
    cv::solve(A, b, p, cv::DECOMP_SVD);
    double err = 0;
    for (int i = 0; i < static_cast<int>(src.size()); ++i) {
      const double ex = p.at<double>(0) * src[i].x + p.at<double>(1) * src[i].y + p.at<double>(2) - dst[i].x;
      const double ey = p.at<double>(3) * src[i].x + p.at<double>(4) * src[i].y + p.at<double>(5) - dst[i].y;
      err = std::max(err, std::hypot(ex, ey));
    }
    worst_min = std::min(worst_min, err);
    EXPECT_GT(std::hypot(w.params[6], w.params[7]), 1e-6);
  }
  EXPECT_GT(worst_min, 0.5) << "some frame pair is nearly affine";
  RecordProperty("min_affine_error_px", std::to_string(worst_min));
}

TEST(Synth, OtherSizesAndCounts) {
  SynthConfig c;
  c.size = {160, 120};
  c.frames = 20;
  c.objects = 6;
  const auto s = generate_synthetic(c);
  EXPECT_EQ(s.frames.front().size(), cv::Size(160, 120));
  std::set<int> ids;
  for (const auto& r : s.ground_truth) ids.insert(r.id);
  EXPECT_EQ(ids.size(), 6u);
  c.objects = 0;
  c.camera_speed = 0;
  const auto still = generate_synthetic(c);
  EXPECT_TRUE(still.ground_truth.empty());
  for (const auto& w : still.ego_truth) EXPECT_NEAR(cv::norm(w.H_cur_prev - cv::Matx33d::eye()), 0, 1e-9);
}

// data/sample is what data/README.md says: the generator's output for its documented command.
TEST(Synth, BundledSampleIsTheGeneratorsOutput) {
  const auto dir = test::sample_dir();
  if (!std::filesystem::is_directory(dir)) GTEST_SKIP() << "no " << dir;
  SynthConfig c;  // egotrack synth data/sample --frames 60 --objects 3 --camera mixed --seed 1
  const auto s = generate_synthetic(c);
  const auto gt = read_mot(dir / "gt.txt");
  ASSERT_EQ(gt.size(), s.ground_truth.size());
  for (std::size_t i = 0; i < gt.size(); ++i) {
    EXPECT_EQ(gt[i].frame, s.ground_truth[i].frame);
    EXPECT_EQ(gt[i].id, s.ground_truth[i].id);
    EXPECT_NEAR(gt[i].box.x, s.ground_truth[i].box.x, 0.005);
    EXPECT_NEAR(gt[i].box.height, s.ground_truth[i].box.height, 0.005);
    EXPECT_EQ(gt[i].confidence, s.ground_truth[i].confidence);
  }
  const auto ego = read_ego_csv(dir / "ego_gt.csv");
  ASSERT_EQ(ego.size(), s.ego_truth.size());
  for (std::size_t i = 0; i < ego.size(); ++i) {
    const cv::Point2d a = ego[i].warp.map({319, 239}), b = s.ego_truth[i].map({319, 239});
    EXPECT_NEAR(cv::norm(a - b), 0, 1e-6);
  }
  const auto files = FrameSequence::list_images(dir);
  ASSERT_EQ(files.size(), s.frames.size());
  for (std::size_t i = 0; i < files.size(); i += 10) {
    const cv::Mat jpg = cv::imread(files[i].string());
    EXPECT_LT(cv::norm(jpg, s.frames[i].color, cv::NORM_L1) / jpg.total() / 3, 4.0) << files[i];  // JPEG q90
  }
}

// The sensor noise is zero-mean with the configured sigma, independent between frames.
TEST(Synth, SensorNoiseHasTheConfiguredSigma) {
  SynthConfig c;
  c.frames = 4;
  c.noise_sigma = 0;
  const auto clean = generate_synthetic(c);
  c.noise_sigma = 2.5;
  const auto noisy = generate_synthetic(c);
  cv::Mat d0, d1;
  clean.frames[1].color.convertTo(d0, CV_32F);
  noisy.frames[1].color.convertTo(d1, CV_32F);
  cv::Mat n1 = d1 - d0;
  clean.frames[2].color.convertTo(d0, CV_32F);
  noisy.frames[2].color.convertTo(d1, CV_32F);
  cv::Mat n2 = d1 - d0;
  cv::Scalar mean, std;
  cv::meanStdDev(n1.reshape(1), mean, std);
  EXPECT_NEAR(mean[0], 0.0, 0.05);
  EXPECT_NEAR(std[0], 2.5, 0.1);  // rounding adds 1/12 variance: sqrt(6.25 + 0.083) = 2.52
  const double corr = n1.reshape(1).dot(n2.reshape(1)) / (cv::norm(n1) * cv::norm(n2));
  EXPECT_LT(std::abs(corr), 0.02);
}

TEST(SynthCli, WritesFramesGroundTruthAndEgoCsv) {
  if (test::cli().empty()) GTEST_SKIP() << "no egotrack program";
  const auto dir = test::scratch("synth_cli");
  const std::string cmd = test::cli().string() + " -q synth " + (dir / "out").string() +
                          " --frames 5 --objects 2 --camera pan --size 160x120 --seed 3";
  ASSERT_EQ(test::run(cmd), 0) << cmd;
  const auto files = FrameSequence::list_images(dir / "out");
  ASSERT_EQ(files.size(), 5u);
  SynthConfig c;
  c.frames = 5;
  c.objects = 2;
  c.camera = CameraMotion::Pan;
  c.size = {160, 120};
  c.seed = 3;
  const auto s = generate_synthetic(c);
  for (std::size_t i = 0; i < files.size(); ++i) {
    EXPECT_EQ(files[i].filename().string(), "frame_00000" + std::to_string(i + 1) + ".png");
    EXPECT_EQ(cv::norm(cv::imread(files[i].string()), s.frames[i].color, cv::NORM_INF), 0) << files[i];
  }
  EXPECT_EQ(read_mot(dir / "out" / "gt.txt").size(), s.ground_truth.size());
  EXPECT_EQ(read_ego_csv(dir / "out" / "ego_gt.csv").size(), 4u);
}

TEST(SynthCli, BadValuesNameTheOption) {
  if (test::cli().empty()) GTEST_SKIP() << "no egotrack program";
  const auto dir = test::scratch("synth_cli_bad");
  const std::vector<std::pair<std::string, std::string>> cases{
      {"--frames 1", "--frames"},      {"--frames abc", "--frames"}, {"--camera dolly", "--camera"},
      {"--size 10x", "--size"},        {"--size 8x8", "--size"},     {"--objects -2", "--objects"},
      {"--seed -1", "--seed"},         {"--format gif", "--format"},
  };
  for (const auto& [args, option] : cases) {
    const auto err = dir / "stderr.txt";
    const std::string cmd =
        test::cli().string() + " synth " + (dir / "out").string() + " " + args + " 2> " + err.string();
    EXPECT_NE(test::run(cmd), 0) << args;
    std::ifstream in(err);
    const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    EXPECT_NE(text.find(option), std::string::npos) << args << " -> " << text;
    // One line, our own checks and CLI11's conversion errors alike.
    EXPECT_EQ(std::count(text.begin(), text.end(), '\n'), 1) << "one line: " << text;
    EXPECT_EQ(text.rfind("egotrack: error: ", 0), 0u) << text;
  }
  EXPECT_FALSE(std::filesystem::exists(dir / "out" / "gt.txt"));
}

// Objects move on their own: the box centre's displacement, after removing the camera motion
// (ego_truth applied to the previous centre), is about the configured 1-4 px per frame.
// Objects stand out: their pixels differ from the background by more than a few grey levels.
TEST(Synth, ObjectsMoveOnTheirOwnAndStandOut) {
  for (auto m : kAllMotions) {
    const auto& s = cached(m, 4, false);
    const auto& bg = cached(m, 4, false, 0);
    const SynthConfig& c = s.config;
    std::map<std::pair<int, int>, cv::Rect2d> box;  // (frame, id) -> box
    for (const auto& r : s.ground_truth) box[{r.frame, r.id}] = r.box;
    const cv::Rect2d inner(2, 2, c.size.width - 4, c.size.height - 4);
    std::map<int, std::vector<double>> own;  // id -> own displacement per frame
    for (const auto& [key, b] : box) {
      const auto prev = box.find({key.first - 1, key.second});
      if (prev == box.end()) continue;
      // Only boxes not cut by the frame edge: their centre is the object's centre.
      if ((b & inner) != b || (prev->second & inner) != prev->second) continue;
      const cv::Point2d c0(prev->second.x + prev->second.width / 2, prev->second.y + prev->second.height / 2);
      const cv::Point2d c1(b.x + b.width / 2, b.y + b.height / 2);
      own[key.second].push_back(cv::norm(c1 - s.ego_truth[static_cast<std::size_t>(key.first - 2)].map(c0)));
    }
    ASSERT_FALSE(own.empty()) << to_string(m);
    for (auto& [id, d] : own) {
      if (d.size() < 5) continue;
      std::nth_element(d.begin(), d.begin() + d.size() / 2, d.end());
      const double median = d[d.size() / 2];
      EXPECT_GT(median, 0.6) << to_string(m) << " id " << id;
      EXPECT_LT(median, 5.5) << to_string(m) << " id " << id;
    }
    cv::Mat diff;
    for (const auto& r : s.ground_truth) {
      if (r.frame % 10 != 0 || r.confidence == 0.0) continue;  // not ignore rows: slivers at the edge
      const auto i = static_cast<std::size_t>(r.frame - 1);
      cv::absdiff(s.frames[i].gray, bg.frames[i].gray, diff);
      const cv::Rect b = cv::Rect(r.box) & cv::Rect(0, 0, diff.cols, diff.rows);
      EXPECT_GT(cv::mean(diff(b))[0], 12.0) << to_string(m) << " frame " << r.frame << " id " << r.id;
    }
  }
}
