// Threshold detector (seed 000, 3.II): histogram threshold, the edge mask against straight
// registration errors, and detection of the moving objects of a generated sequence scored
// with seed 000's object-level TPR / FDR.
#include <cmath>
#include <fstream>
#include <numbers>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include "egotrack/evidence/threshold_detector.hpp"
#include "egotrack/core/error.hpp"
#include "egotrack/evaluation/metrics.hpp"
#include "egotrack/synthetic/planar_scene.hpp"
#include "egotrack/registration/fourier_mellin.hpp"
#include "egotrack/io/ego_csv.hpp"
#include "egotrack/io/mot.hpp"
#include "test_support.hpp"

namespace egotrack {
namespace {

MotionEvidence make_evidence(const cv::Mat& diff, int frame = 2) {
  MotionEvidence ev;
  ev.frame = frame;
  ev.trusted = true;
  ev.diff = diff;
  ev.valid = cv::Mat(diff.size(), CV_8U, cv::Scalar(255));
  cv::integral(diff, ev.integral, CV_64F);
  return ev;
}

Frame make_frame(const cv::Mat& gray, int index = 2) {
  Frame f;
  f.index = index;
  f.gray = gray;
  cv::cvtColor(gray, f.color, cv::COLOR_GRAY2BGR);
  return f;
}

double overlap(const cv::Rect2d& a, const cv::Rect2d& b) { return (a & b).area(); }

// The scene of the edge-mask test: a frame with a long straight step edge at x = 160 and a
// compact object; I_d with a thin bright line along the edge (what 1-2 px of misregistration
// leaves there) and a blob on the object.
struct EdgeScene {
  cv::Mat gray = cv::Mat(240, 320, CV_8U, cv::Scalar(60));
  cv::Mat diff = cv::Mat(240, 320, CV_32F, cv::Scalar(0));
  cv::Rect blob{60, 90, 30, 30};
  EdgeScene() {
    gray(cv::Rect(160, 0, 160, 240)).setTo(180);
    gray(blob).setTo(120);
    diff(cv::Rect(157, 15, 6, 210)).setTo(0.5);
    diff(blob).setTo(0.6);
  }
};

TEST(ThresholdDetector, EdgeMaskRemovesThinStripeAndKeepsBlob) {
  const EdgeScene scene;
  const auto ev = make_evidence(scene.diff);
  const auto cur = make_frame(scene.gray);
  for (EdgeMaskSource source : {EdgeMaskSource::Frame, EdgeMaskSource::Threshold}) {
    DetectionConfig cfg;
    cfg.edge_source = source;
    ThresholdDetector masked(cfg);
    const auto boxes = masked.detect(ev, cur);
    ASSERT_EQ(boxes.size(), 1u) << to_string(source);
    EXPECT_GT(overlap(boxes[0], scene.blob), 0.8 * scene.blob.area()) << to_string(source);
    EXPECT_LT(boxes[0].area(), 1.5 * scene.blob.area()) << to_string(source);
    // The stripe is gone from the foreground, the blob is not.
    EXPECT_EQ(cv::countNonZero(masked.foreground()(cv::Rect(155, 15, 10, 210))), 0) << to_string(source);
    EXPECT_GT(cv::countNonZero(masked.foreground()(scene.blob)), scene.blob.area() / 2) << to_string(source);
  }
  // Without the edge mask the stripe is a (false) detection.
  DetectionConfig off;
  off.edge_mask = false;
  ThresholdDetector plain(off);
  const auto boxes = plain.detect(ev, cur);
  ASSERT_EQ(boxes.size(), 2u);
  const bool has_stripe = std::any_of(boxes.begin(), boxes.end(), [](const cv::Rect2d& b) {
    return b.height > 150 && b.width < 12;
  });
  EXPECT_TRUE(has_stripe);
}

TEST(ThresholdDetector, ThresholdFollowsTheNoiseFromTheHistogram) {
  cv::RNG rng(2);
  cv::Mat diff(240, 320, CV_32F);
  const cv::Rect blob(200, 50, 40, 40);
  // Quiet background: the absolute floor rules.
  rng.fill(diff, cv::RNG::UNIFORM, 0.0, 0.02);
  diff(blob).setTo(0.7);
  DetectionConfig cfg;
  cfg.edge_mask = false;
  ThresholdDetector det(cfg);
  const auto cur = make_frame(cv::Mat(240, 320, CV_8U, cv::Scalar(100)));
  auto boxes = det.detect(make_evidence(diff), cur);
  EXPECT_DOUBLE_EQ(det.last_threshold(), cfg.threshold);
  ASSERT_EQ(boxes.size(), 1u);
  EXPECT_GT(overlap(boxes[0], blob), 0.9 * blob.area());
  // Noisy background, uniform in [0, 0.2]: its q-quantile is about 0.2 q, so the threshold
  // must be noise_factor * 0.2 q (0.36 by default). A fixed threshold of 0.06 would make the
  // whole frame foreground; the histogram one does not.
  rng.fill(diff, cv::RNG::UNIFORM, 0.0, 0.2);
  diff(blob).setTo(0.7);
  boxes = det.detect(make_evidence(diff), cur);
  // (Within 0.02: the blob's pixels raise the quantile a little, and the histogram has
  // 1/256-wide bins.)
  EXPECT_NEAR(det.last_threshold(), cfg.noise_factor * 0.2 * cfg.quantile, 0.02);
  EXPECT_GT(det.last_threshold(), 2 * cfg.threshold);
  ASSERT_EQ(boxes.size(), 1u);
  EXPECT_GT(overlap(boxes[0], blob), 0.9 * blob.area());
  EXPECT_LT(boxes[0].area(), 1.2 * blob.area());
}

TEST(ThresholdDetector, SmallAndSparseBlobsAreDropped) {
  cv::Mat diff(240, 320, CV_32F, cv::Scalar(0));
  diff(cv::Rect(10, 10, 4, 4)).setTo(0.8);  // too small
  // A sparse ring: its box is mostly empty (fill below min_fill).
  cv::rectangle(diff, cv::Rect(100, 60, 120, 120), cv::Scalar(0.8), 2);
  const cv::Rect solid(250, 150, 30, 40);
  diff(solid).setTo(0.8);
  DetectionConfig cfg;
  cfg.edge_mask = false;
  cfg.close_size = 0;
  cfg.min_fill = 0.2;
  ThresholdDetector det(cfg);
  const auto boxes = det.detect(make_evidence(diff), make_frame(cv::Mat(240, 320, CV_8U, cv::Scalar(90))));
  ASSERT_EQ(boxes.size(), 1u);
  EXPECT_EQ(boxes[0], cv::Rect2d(solid));
}

TEST(ThresholdDetector, UntrustedEvidenceGivesNoBoxesAndBadInputThrows) {
  const EdgeScene scene;
  auto ev = make_evidence(scene.diff);
  ev.trusted = false;
  ThresholdDetector det{DetectionConfig{}};
  EXPECT_TRUE(det.detect(ev, make_frame(scene.gray)).empty());
  ev.trusted = true;
  EXPECT_THROW((void)det.detect(ev, make_frame(cv::Mat(120, 160, CV_8U, cv::Scalar(0)))), InputError);
  DetectionConfig bad;
  bad.threshold = 1.5;
  EXPECT_THROW(ThresholdDetector{bad}, ConfigError);
  bad = DetectionConfig{};
  bad.canny_high = 10;
  EXPECT_THROW(ThresholdDetector{bad}, ConfigError);
  EXPECT_EQ(parse_enum<EdgeMaskSource>("threshold"), EdgeMaskSource::Threshold);
  EXPECT_THROW((void)parse_enum<EdgeMaskSource>("canny"), ConfigError);
}

// ---------------------------------------------------------------------------------------
// A generated sequence: a textured background seen by a camera that rotates, zooms and
// pans (similarity), with textured objects that move on their own.

cv::Mat make_texture(cv::Size size, unsigned seed, const std::vector<double>& sigmas, double lo, double hi) {
  cv::RNG rng(seed);
  cv::Mat acc = cv::Mat::zeros(size, CV_32F), noise(size, CV_32F), blurred;
  for (double sigma : sigmas) {
    rng.fill(noise, cv::RNG::NORMAL, 0.0, 1.0);
    cv::GaussianBlur(noise, blurred, cv::Size(0, 0), sigma);
    cv::normalize(blurred, blurred, -1.0, 1.0, cv::NORM_MINMAX);
    acc += blurred;
  }
  cv::normalize(acc, acc, lo, hi, cv::NORM_MINMAX);
  cv::Mat img;
  acc.convertTo(img, CV_8U);
  return img;
}

struct Object {
  cv::Mat texture;
  cv::Point2d pos, vel;  // top-left, pixels per frame
};

struct Sequence {
  std::vector<Frame> frames;
  std::vector<std::vector<cv::Rect2d>> truth;  // per frame
};

Sequence generate(int n_frames, unsigned seed) {
  const cv::Size frame(320, 240);
  const cv::Mat background = make_texture({900, 900}, seed, {1.5, 4.0, 12.0}, 40, 200);
  cv::RNG rng(seed + 1);
  std::vector<Object> objects;
  for (int k = 0; k < 3; ++k) {
    const int w = rng.uniform(26, 40), h = rng.uniform(30, 48);
    Object o;
    o.texture = make_texture({w, h}, seed + 10 + static_cast<unsigned>(k), {1.0, 3.0}, 0, 255);
    o.pos = {40.0 + 90.0 * k, rng.uniform(30.0, 150.0)};
    o.vel = {rng.uniform(2.5, 4.0) * (k % 2 ? -1 : 1), rng.uniform(-3.0, 3.0)};
    objects.push_back(o);
  }
  Sequence seq;
  for (int t = 0; t < n_frames; ++t) {
    // Camera: frame pixel -> canvas pixel, rotating 0.7 deg, zooming 0.6 % and panning a few
    // pixels per frame about the frame centre.
    const double theta = 0.7 * t * std::numbers::pi / 180.0, s = 1.0 + 0.006 * t;
    const double a = std::cos(theta) / s, b = std::sin(theta) / s;
    const cv::Point2d c(450 + 3.0 * t, 450 - 2.0 * t), fc((frame.width - 1) / 2.0, (frame.height - 1) / 2.0);
    const cv::Mat G = (cv::Mat_<double>(2, 3) << a, -b, c.x - a * fc.x + b * fc.y, b, a, c.y - b * fc.x - a * fc.y);
    Frame f;
    f.index = t + 1;
    cv::warpAffine(background, f.gray, G, frame, cv::INTER_LINEAR | cv::WARP_INVERSE_MAP, cv::BORDER_REFLECT101);
    std::vector<cv::Rect2d> boxes;
    for (auto& o : objects) {
      if (t > 0) {
        o.pos += o.vel;
        if (o.pos.x < 5 || o.pos.x + o.texture.cols > frame.width - 5) o.vel.x = -o.vel.x;
        if (o.pos.y < 5 || o.pos.y + o.texture.rows > frame.height - 5) o.vel.y = -o.vel.y;
      }
      const cv::Rect r(cvRound(o.pos.x), cvRound(o.pos.y), o.texture.cols, o.texture.rows);
      o.texture.copyTo(f.gray(r));
      boxes.emplace_back(r);
    }
    cv::cvtColor(f.gray, f.color, cv::COLOR_GRAY2BGR);
    seq.frames.push_back(f);
    seq.truth.push_back(boxes);
  }
  return seq;
}

// The compensated difference as the lead's compensate() defines it (blur 3, margin 4,
// noise floor 0.04; warped_prev is the blurred previous frame, warped), built here so the
// test does not depend on it.
MotionEvidence compensate_here(const Frame& prev, const Frame& cur, const EgoMotion& em) {
  const cv::Matx33d& H = em.warp.H_cur_prev;
  const cv::Mat A = (cv::Mat_<double>(2, 3) << H(0, 0), H(0, 1), H(0, 2), H(1, 0), H(1, 1), H(1, 2));
  cv::Mat warped, valid, p, c, diff;
  cv::GaussianBlur(prev.gray, p, cv::Size(3, 3), 0, 0, cv::BORDER_REPLICATE);
  cv::GaussianBlur(cur.gray, c, cv::Size(3, 3), 0, 0, cv::BORDER_REPLICATE);
  cv::warpAffine(p, warped, A, cur.gray.size(), cv::INTER_LINEAR);
  cv::warpAffine(cv::Mat(cur.gray.size(), CV_8U, cv::Scalar(255)), valid, A, cur.gray.size(), cv::INTER_NEAREST);
  cv::erode(valid, valid, cv::getStructuringElement(cv::MORPH_RECT, cv::Size(9, 9)));
  cv::absdiff(warped, c, diff);
  diff.convertTo(diff, CV_32F, 1.0 / 255.0);
  cv::threshold(diff, diff, 0.04, 0, cv::THRESH_TOZERO);
  diff.setTo(0, valid == 0);
  MotionEvidence ev = make_evidence(diff, cur.index);
  ev.valid = valid;
  ev.trusted = em.ok;
  ev.warped_prev = warped;
  return ev;
}

// Seed 000's object-level scores (Eq. 5, Omega_b = Omega_g = 0.5): a ground-truth box is a
// true positive when the detections overlapping it cover more than half of it and each
// counted detection has more than half of its own area inside it; a false negative when no
// detection touches it; a detection is a false positive when it touches no ground truth.
struct Scores {
  int tp = 0, fn = 0, fp = 0, gt = 0, detections = 0;
  [[nodiscard]] double tpr() const { return gt ? static_cast<double>(tp) / gt : 0.0; }
  [[nodiscard]] double fdr() const { return detections ? static_cast<double>(fp) / detections : 0.0; }
};

void score_frame(const std::vector<cv::Rect2d>& truth, const std::vector<cv::Rect2d>& found, Scores& s) {
  s.gt += static_cast<int>(truth.size());
  s.detections += static_cast<int>(found.size());
  for (const auto& g : truth) {
    double covered = 0;
    bool touched = false;
    for (const auto& d : found) {
      const double o = overlap(g, d);
      if (o <= 0) continue;
      touched = true;
      if (o > 0.5 * d.area()) covered += o;
    }
    if (covered > 0.5 * g.area()) ++s.tp;
    if (!touched) ++s.fn;
  }
  for (const auto& d : found) {
    const bool touches = std::any_of(truth.begin(), truth.end(), [&](const cv::Rect2d& g) { return overlap(g, d) > 0; });
    if (!touches) ++s.fp;
  }
}

TEST(ThresholdDetector, FindsMovingObjectsOfAGeneratedSequence) {
  const Sequence seq = generate(20, 21);
  FourierMellinEstimator fm{FourierMellinConfig{}};
  ThresholdDetector det{DetectionConfig{}};
  Scores s;
  for (size_t t = 1; t < seq.frames.size(); ++t) {
    const EgoMotion em = fm.estimate(seq.frames[t - 1], seq.frames[t]);
    ASSERT_TRUE(em.ok) << em.message;
    const auto boxes = det.detect(compensate_here(seq.frames[t - 1], seq.frames[t], em), seq.frames[t]);
    score_frame(seq.truth[t], boxes, s);
  }
  std::printf("generated sequence: TPR %.3f FNR %.3f FDR %.3f (tp %d fn %d fp %d gt %d detections %d)\n", s.tpr(),
              s.gt ? static_cast<double>(s.fn) / s.gt : 0.0, s.fdr(), s.tp, s.fn, s.fp, s.gt, s.detections);
  EXPECT_GE(s.tpr(), 0.7);
  EXPECT_LE(s.fdr(), 0.1);
}

// The generator's sequences (synth.hpp): Fourier-Mellin ego-motion, the compensated
// difference, the detector; scored with evaluation.hpp's seed 000 object scores, pooled over
// six seeds per camera motion (single sequences vary: 3 objects, ~40 GT boxes each). Objects
// less than 30% in view are ignore rows of the ground truth (synth.hpp): a detection on one is
// neither a hit nor a false one. Every other detection counts.
TEST(ThresholdDetector, SeedObjectScoresOnGeneratorSequences) {
  for (CameraMotion motion : {CameraMotion::Mixed, CameraMotion::Rotate, CameraMotion::Zoom}) {
    std::vector<BoxRecord> gt_all, results_all;
    for (unsigned seed = 1; seed <= 6; ++seed) {
      SynthConfig sc;
      sc.frames = 24;
      sc.camera = motion;
      sc.seed = seed;
      const SynthSequence seq = generate_synthetic(sc);
      FourierMellinEstimator fm{FourierMellinConfig{}};
      ThresholdDetector det{DetectionConfig{}};
      std::vector<BoxRecord> results, gt;
      for (size_t t = 1; t < seq.frames.size(); ++t) {
        const EgoMotion em = fm.estimate(seq.frames[t - 1], seq.frames[t]);
        const auto ev = compensate_here(seq.frames[t - 1], seq.frames[t], em);
        for (const auto& box : det.detect(ev, seq.frames[t])) {
          results.push_back(BoxRecord{seq.frames[t].index, -1, box, 1.0, -1});
        }
      }
      // The first frame has no difference: score frames 2..N.
      for (const auto& r : seq.ground_truth)
        if (r.frame > 1) gt.push_back(r);
      const ObjectScores o = evaluate(gt, results).objects;
      std::printf("generator %-6s seed %u: TPR %.3f FDR %.3f (tp %d partial %d fn %d fp %d gt %d detections %d)\n",
                  std::string(to_string(motion)).c_str(), seed, o.tpr, o.fdr, o.n_tp, o.n_partial, o.n_fn, o.n_fp,
                  o.n_gt, o.n_detections);
      // Pool: frame numbers made unique per seed, so evaluate() sees one long sequence.
      for (auto r : gt) {
        r.frame += 1000 * static_cast<int>(seed);
        gt_all.push_back(r);
      }
      for (auto r : results) {
        r.frame += 1000 * static_cast<int>(seed);
        results_all.push_back(r);
      }
    }
    const ObjectScores o = evaluate(gt_all, results_all).objects;
    std::printf("generator %-6s seeds 1-6: TPR %.3f FNR %.3f FDR %.3f (tp %d partial %d fn %d fp %d gt %d detections %d)\n",
                std::string(to_string(motion)).c_str(), o.tpr, o.fnr, o.fdr, o.n_tp, o.n_partial, o.n_fn, o.n_fp,
                o.n_gt, o.n_detections);
    EXPECT_GE(o.tpr, 0.7) << to_string(motion);
    EXPECT_LE(o.fdr, 0.1) << to_string(motion);
  }
}

// The shift gate is what holds the FDR where the registration is a fraction of a pixel off:
// generator seed 1 (mixed, rotate), whose Fourier-Mellin warps err by ~0.5 px, has many false
// detections of misregistered texture without it.
TEST(ThresholdDetector, ShiftGateDropsMisregistrationResidue) {
  for (CameraMotion motion : {CameraMotion::Mixed, CameraMotion::Rotate}) {
    SynthConfig sc;
    sc.frames = 24;
    sc.camera = motion;
    sc.seed = 1;
    const SynthSequence seq = generate_synthetic(sc);
    FourierMellinEstimator fm{FourierMellinConfig{}};
    DetectionConfig off;
    off.shift_tolerance = 0;
    ThresholdDetector gated{DetectionConfig{}}, plain{off};
    std::vector<BoxRecord> with, without;
    for (size_t t = 1; t < seq.frames.size(); ++t) {
      const EgoMotion em = fm.estimate(seq.frames[t - 1], seq.frames[t]);
      const auto ev = compensate_here(seq.frames[t - 1], seq.frames[t], em);
      for (const auto& box : gated.detect(ev, seq.frames[t])) with.push_back({seq.frames[t].index, -1, box, 1.0, -1});
      for (const auto& box : plain.detect(ev, seq.frames[t])) without.push_back({seq.frames[t].index, -1, box, 1.0, -1});
      // The gate marks some pixels unexplained where objects are, not everywhere.
      const double share = cv::countNonZero(gated.shift_gate()) / static_cast<double>(seq.frames[t].gray.total());
      EXPECT_LT(share, 0.2) << to_string(motion) << " frame " << t + 1;
    }
    const ObjectScores a = evaluate(seq.ground_truth, with).objects, b = evaluate(seq.ground_truth, without).objects;
    std::printf("generator %-6s seed 1: with the gate TPR %.3f FDR %.3f, without TPR %.3f FDR %.3f\n",
                std::string(to_string(motion)).c_str(), a.tpr, a.fdr, b.tpr, b.fdr);
    EXPECT_GT(b.fdr, 0.3) << to_string(motion) << ": the sequence no longer shows the problem";
    EXPECT_LE(a.fdr, 0.1) << to_string(motion);
    EXPECT_GE(a.tpr, 0.7) << to_string(motion);
  }
}

TEST(DetectCommand, WritesBoxesThatEvalScores) {
  if (test::cli().empty()) GTEST_SKIP() << "the egotrack program is not built";
  SynthConfig sc;
  sc.frames = 8;
  sc.seed = 3;
  const auto dir = test::scratch("detect_cli");
  write_synthetic(generate_synthetic(sc), dir / "seq");
  const auto boxes = dir / "boxes.txt";
  ASSERT_EQ(test::run(test::cli().string() + " -q detect " + (dir / "seq").string() + " --boxes " + boxes.string() +
                      " --ego " + (dir / "ego.csv").string() + " > " + (dir / "log.txt").string()),
            0);
  const auto rows = read_mot(boxes);
  ASSERT_FALSE(rows.empty());
  for (const auto& r : rows) {
    EXPECT_EQ(r.id, -1);
    EXPECT_GE(r.frame, 2);
    EXPECT_LE(r.frame, 8);
  }
  EXPECT_EQ(read_ego_csv(dir / "ego.csv").size(), 7u);
  EXPECT_EQ(test::run(test::cli().string() + " -q eval --gt " + (dir / "seq" / "gt.txt").string() + " --boxes " +
                      boxes.string() + " > " + (dir / "eval.txt").string()),
            0);
  // eval reads eval.* from --config / --set; its flags override them.
  auto eval_json = [&](const std::string& extra) {
    const auto r = test::capture(test::cli().string() + " -q eval --json --gt " + (dir / "seq" / "gt.txt").string() +
                                 " --boxes " + boxes.string() + " " + extra);
    EXPECT_EQ(r.status, 0) << extra << ": " << r.text;
    return r.text;
  };
  const auto iou_of = [](const std::string& text) {
    const auto at = text.find("\"iou\":");
    return at == std::string::npos ? -1.0 : std::stod(text.substr(at + 6));
  };
  EXPECT_DOUBLE_EQ(iou_of(eval_json("")), 0.5);
  EXPECT_DOUBLE_EQ(iou_of(eval_json("--set eval.iou=0.3")), 0.3);
  {
    std::ofstream cfg(dir / "eval.yaml");
    cfg << "eval:\n  iou: 0.7\n";
  }
  EXPECT_DOUBLE_EQ(iou_of(eval_json("--config " + (dir / "eval.yaml").string())), 0.7);
  EXPECT_DOUBLE_EQ(iou_of(eval_json("--config " + (dir / "eval.yaml").string() + " --iou 0.4")), 0.4);
  const auto bad = test::capture(test::cli().string() + " -q eval --gt " + (dir / "seq" / "gt.txt").string() +
                                 " --boxes " + boxes.string() + " --set eval.iou=2");
  EXPECT_NE(bad.status, 0);
  EXPECT_NE(bad.text.find("eval.iou"), std::string::npos) << bad.text;
  // A missing input is a one-line error and a non-zero exit.
  EXPECT_NE(test::run(test::cli().string() + " -q detect " + (dir / "nothing").string() + " 2> " +
                      (dir / "err.txt").string()),
            0);
}

}  // namespace
}  // namespace egotrack
