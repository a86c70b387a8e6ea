// Evaluation metrics on small cases computed by hand (the arithmetic is in the comments).
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <map>
#include <random>
#include <set>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "egotrack/core/error.hpp"
#include "egotrack/evaluation/metrics.hpp"
#include "test_support.hpp"

namespace egotrack {
namespace {

BoxRecord box(int frame, int id, double x, double y, double w, double h, double conf = 1.0, int cls = 1) {
  BoxRecord r;
  r.frame = frame;
  r.id = id;
  r.box = {x, y, w, h};
  r.confidence = conf;
  r.object_class = cls;
  return r;
}
// A result row (class -1 as the writers produce).
BoxRecord res(int frame, int id, double x, double y, double w = 10, double h = 10) {
  return box(frame, id, x, y, w, h, 1.0, -1);
}

TEST(EvaluationGeometry, IouOfKnownBoxes) {
  EXPECT_DOUBLE_EQ(iou({0, 0, 10, 10}, {0, 0, 10, 10}), 1.0);
  EXPECT_DOUBLE_EQ(iou({0, 0, 10, 10}, {5, 0, 10, 10}), 50.0 / 150.0);
  EXPECT_DOUBLE_EQ(iou({0, 0, 10, 10}, {10, 0, 10, 10}), 0.0);  // touching edges: no area
  EXPECT_DOUBLE_EQ(iou({0, 0, 0, 0}, {0, 0, 0, 0}), 0.0);
}

TEST(EvaluationGeometry, UnionAndCoveredAreaCountOverlapOnce) {
  const std::vector<cv::Rect2d> two{{0, 0, 12, 10}, {8, 0, 12, 10}};  // 120 + 120 - 40
  EXPECT_DOUBLE_EQ(union_area(two), 200.0);
  // Three boxes, one inside another, plus an L shape: 100 + (20x5 - overlap 5x5) = 175.
  const std::vector<cv::Rect2d> three{{0, 0, 10, 10}, {2, 2, 3, 3}, {5, 5, 20, 5}};
  EXPECT_DOUBLE_EQ(union_area(three), 100.0 + 100.0 - 25.0);
  EXPECT_DOUBLE_EQ(covered_area({0, 0, 20, 10}, two), 200.0);
  EXPECT_DOUBLE_EQ(covered_area({0, 0, 10, 10}, two), 100.0);
  EXPECT_DOUBLE_EQ(covered_area({100, 100, 10, 10}, two), 0.0);
  EXPECT_DOUBLE_EQ(union_area({}), 0.0);
}

// 2 frames, 2 GT objects each, 3 results.
// Frame 1: A (0,0,10,10), B (20,0,10,10); r1 = A exactly (IoU 1), r2 (25,0) with B:
//   overlap 5x10 = 50, union 150, IoU 1/3 < 0.5 -> r2 FP, B FN.
// Frame 2: same GT; r3 (22,0) with B: overlap 80, union 120, IoU 2/3 -> TP; A FN.
// Totals: gt 4, detections 3, tp 2, fp 1, fn 2; precision 2/3, recall 1/2,
// F1 = 2*2 / (4 + 3) = 4/7; mean IoU of matches (1 + 2/3) / 2 = 5/6.
TEST(EvaluationDetectionScores, TwoFramesTwoObjectsThreeResults) {
  const std::vector<BoxRecord> gt{box(1, 1, 0, 0, 10, 10), box(1, 2, 20, 0, 10, 10), box(2, 1, 0, 0, 10, 10),
                                  box(2, 2, 20, 0, 10, 10)};
  const std::vector<BoxRecord> results{res(1, -1, 0, 0), res(1, -1, 25, 0), res(2, -1, 22, 0)};
  const auto r = evaluate(gt, results);
  EXPECT_EQ(r.frames, 2);
  EXPECT_EQ(r.detection.gt, 4);
  EXPECT_EQ(r.detection.detections, 3);
  EXPECT_EQ(r.detection.tp, 2);
  EXPECT_EQ(r.detection.fp, 1);
  EXPECT_EQ(r.detection.fn, 2);
  EXPECT_DOUBLE_EQ(r.detection.precision, 2.0 / 3.0);
  EXPECT_DOUBLE_EQ(r.detection.recall, 0.5);
  EXPECT_DOUBLE_EQ(r.detection.f1, 4.0 / 7.0);
  EXPECT_DOUBLE_EQ(r.detection.mean_iou, 5.0 / 6.0);
  EXPECT_FALSE(r.mot.computed);  // id -1: untracked detections
}

// G1 (0,0,10,10), G2 (4,0,10,10); R1 (1,0): IoU with G1 9/11, with G2 7/13;
// R2 (-2,0): IoU with G1 8/12, with G2 4/16. Greedy by IoU takes R1-G1 and leaves R2-G2
// (0.25, no match): 1 TP. The optimal matching is R1-G2, R2-G1: 2 TP.
TEST(EvaluationDetectionScores, MatchingIsOptimalNotGreedy) {
  const std::vector<BoxRecord> gt{box(1, 1, 0, 0, 10, 10), box(1, 2, 4, 0, 10, 10)};
  const std::vector<BoxRecord> results{res(1, -1, 1, 0), res(1, -1, -2, 0)};
  const auto r = evaluate(gt, results);
  EXPECT_EQ(r.detection.tp, 2);
  EXPECT_EQ(r.detection.fp, 0);
  EXPECT_DOUBLE_EQ(r.detection.mean_iou, (7.0 / 13.0 + 8.0 / 12.0) / 2.0);
}

TEST(EvaluationDetectionScores, IouThresholdIsAnOption) {
  // IoU 1/3: no match at 0.5, a match at 0.3.
  const std::vector<BoxRecord> gt{box(1, 1, 0, 0, 10, 10)};
  const std::vector<BoxRecord> results{res(1, -1, 5, 0)};
  EXPECT_EQ(evaluate(gt, results).detection.tp, 0);
  EvaluationOptions o;
  o.iou = 0.3;
  EXPECT_EQ(evaluate(gt, results, o).detection.tp, 1);
  // IoU exactly 0.5 matches at 0.5 (>=): (0,0,10,10) vs (0,0,10,5) -> 50 / 100.
  EXPECT_EQ(evaluate(gt, {res(1, -1, 0, 0, 10, 5)}).detection.tp, 1);
}

// Seed 000 section 4, one frame:
// g  (0,0,20,10), area 200, covered by d1 (0,0,12,10) and d2 (8,0,12,10): each alone covers
//    120 of 200 (> 100) but together they cover 200 > 0.5*200 of g, and their union (200)
//    overlaps g by 200 > 0.5*200 of the blob -> TP (several detections count together).
// h  (50,50,10,10) with nothing on it -> FN.
// k  (200,0,10,10) under d4 (200,0,10,30): overlap 100 > 0.5*100 of k, but the blob is 300
//    and 100 < 0.5*300 -> neither TP nor FN (partial).
// d3 (100,100,5,5) overlaps no GT -> FP.
// n_gt 3, n_tp 1, n_fn 1, n_partial 1, n_detections 4, n_fp 1; TPR 1/3, FNR 1/3, FDR 1/4.
TEST(EvaluationObjectScores, SeedMultiBlobTruePositiveAndTheOtherCases) {
  const std::vector<BoxRecord> gt{box(1, 1, 0, 0, 20, 10), box(1, 2, 50, 50, 10, 10), box(1, 3, 200, 0, 10, 10)};
  const std::vector<BoxRecord> results{res(1, -1, 0, 0, 12, 10), res(1, -1, 8, 0, 12, 10),
                                       res(1, -1, 100, 100, 5, 5), res(1, -1, 200, 0, 10, 30)};
  const auto r = evaluate(gt, results);
  EXPECT_EQ(r.objects.n_gt, 3);
  EXPECT_EQ(r.objects.n_tp, 1);
  EXPECT_EQ(r.objects.n_fn, 1);
  EXPECT_EQ(r.objects.n_partial, 1);
  EXPECT_EQ(r.objects.n_detections, 4);
  EXPECT_EQ(r.objects.n_fp, 1);
  EXPECT_DOUBLE_EQ(r.objects.tpr, 1.0 / 3.0);
  EXPECT_DOUBLE_EQ(r.objects.fnr, 1.0 / 3.0);
  EXPECT_DOUBLE_EQ(r.objects.fdr, 0.25);
  // At IoU 0.5 one-to-one: g matches d1 or d2 (IoU 120/200 = 0.6 each), the other half is a
  // false positive, and k is missed (IoU with d4 100/300): the two scores answer different
  // questions.
  EXPECT_EQ(r.detection.tp, 1);
  EXPECT_EQ(r.detection.fp, 3);
}

// Half of g covered by each of two detections that do not overlap: each covers exactly half
// (not more), together all of it -> TP only when counted together.
TEST(EvaluationObjectScores, HalvesOnlyCountTogether) {
  const std::vector<BoxRecord> gt{box(1, 1, 0, 0, 20, 10)};
  const auto both = evaluate(gt, {res(1, -1, 0, 0, 10, 10), res(1, -1, 10, 0, 10, 10)});
  EXPECT_EQ(both.objects.n_tp, 1);
  const auto one = evaluate(gt, {res(1, -1, 0, 0, 10, 10)});
  EXPECT_EQ(one.objects.n_tp, 0);  // 100 is not > 0.5 * 200
  EXPECT_EQ(one.objects.n_partial, 1);
  EXPECT_EQ(one.objects.n_fn, 0);
}

// Neighbours in a crowd: g1 (0,0,10,20) and a big g2 (8,0,30,40) overlap by a 2 px strip.
// Exact detections d1 = g1 and d2 = g2: d2 touches g1 (area 40) but is attributed to g2
// (area 1200), so g1's blob is d1 alone -> TP, and g2's is d2 -> TP. Counting every box that
// touches g1 would make g1's blob 1360 px, which it covers by only 200 (< 680): a perfect
// detection scored as a miss.
// A single box over both people (0,0,38,40) is attributed to g2 (1200 > 200): g2's blob is
// 1520, covered 1200 (> 760) -> TP; g1 is overlapped but has no box of its own -> partial.
TEST(EvaluationObjectScores, DetectionsBelongToTheObjectTheyOverlapMost) {
  const std::vector<BoxRecord> gt{box(1, 1, 0, 0, 10, 20), box(1, 2, 8, 0, 30, 40)};
  const auto exact = evaluate(gt, {res(1, -1, 0, 0, 10, 20), res(1, -1, 8, 0, 30, 40)});
  EXPECT_EQ(exact.objects.n_tp, 2);
  EXPECT_EQ(exact.objects.n_partial, 0);
  EXPECT_EQ(exact.objects.n_fp, 0);
  const auto merged = evaluate(gt, {res(1, -1, 0, 0, 38, 40)});
  EXPECT_EQ(merged.objects.n_tp, 1);
  EXPECT_EQ(merged.objects.n_partial, 1);
  EXPECT_EQ(merged.objects.n_fn, 0);
  EXPECT_EQ(merged.objects.n_detections, 1);
}

// Two GT ids over 4 frames. GT 1 at (0,0) is covered by track 7 in frames 1-2 and by track
// 8 in frames 3-4 (one ID switch at frame 3); GT 2 at (50,0) by track 9 throughout; track 10
// is a false positive in frame 4.
// CLEAR MOT: gt 8, matches 8, fn 0, fp 1, idsw 1 -> MOTA = 1 - (0 + 1 + 1) / 8 = 0.75;
// MOTP = 1 (all matches exact).
// IDF1: co-occurrences (1,7) = 2, (1,8) = 2, (2,9) = 4; best one-to-one: 1-7 (or 1-8) and 2-9
// -> IDTP 6, IDFN = 8 - 6 = 2, IDFP = 9 - 6 = 3; IDF1 = 12 / (12 + 3 + 2) = 12/17,
// IDP = 6/9, IDR = 6/8.
TEST(EvaluationMotScores, IdSwitchGivesKnownMotaAndIdf1) {
  std::vector<BoxRecord> gt, tracks;
  for (int f = 1; f <= 4; ++f) {
    gt.push_back(box(f, 1, 0, 0, 10, 10));
    gt.push_back(box(f, 2, 50, 0, 10, 10));
    tracks.push_back(res(f, f <= 2 ? 7 : 8, 0, 0));
    tracks.push_back(res(f, 9, 50, 0));
  }
  tracks.push_back(res(4, 10, 100, 100));
  const auto r = evaluate(gt, tracks);
  ASSERT_TRUE(r.mot.computed);
  EXPECT_EQ(r.mot.gt, 8);
  EXPECT_EQ(r.mot.detections, 9);
  EXPECT_EQ(r.mot.matches, 8);
  EXPECT_EQ(r.mot.fn, 0);
  EXPECT_EQ(r.mot.fp, 1);
  EXPECT_EQ(r.mot.id_switches, 1);
  EXPECT_EQ(r.mot.fragmentations, 0);
  EXPECT_DOUBLE_EQ(r.mot.mota, 0.75);
  EXPECT_DOUBLE_EQ(r.mot.motp, 1.0);
  EXPECT_EQ(r.mot.idtp, 6);
  EXPECT_EQ(r.mot.idfn, 2);
  EXPECT_EQ(r.mot.idfp, 3);
  EXPECT_DOUBLE_EQ(r.mot.idf1, 12.0 / 17.0);
  EXPECT_DOUBLE_EQ(r.mot.idp, 6.0 / 9.0);
  EXPECT_DOUBLE_EQ(r.mot.idr, 6.0 / 8.0);
  EXPECT_EQ(r.mot.gt_ids, 2);
  EXPECT_EQ(r.mot.track_ids, 4);
  EXPECT_EQ(r.mot.mostly_tracked, 2);
  ASSERT_EQ(r.per_frame.size(), 4u);
  EXPECT_EQ(r.per_frame[2].frame, 3);
  EXPECT_EQ(r.per_frame[2].id_switches, 1);  // the switch happens at frame 3
  EXPECT_EQ(r.per_frame[0].id_switches + r.per_frame[1].id_switches + r.per_frame[3].id_switches, 0);
  EXPECT_EQ(r.per_frame[3].fp, 1);
  EXPECT_EQ(r.per_frame[3].tp, 2);
}

// CLEAR MOT keeps a still-valid correspondence: frame 2 has track 5 at IoU 8/12 and track 6
// at IoU 1 on GT 1, which was matched to 5 in frame 1. Keeping 5 gives no switch and one FP
// (track 6); a fresh Hungarian each frame would take 6 and count a switch.
// MOTP = (1 + 2/3) / 2 = 5/6; MOTA = 1 - (0 + 1 + 0) / 2 = 0.5.
TEST(EvaluationMotScores, KeepsValidCorrespondence) {
  const std::vector<BoxRecord> gt{box(1, 1, 0, 0, 10, 10), box(2, 1, 0, 0, 10, 10)};
  const std::vector<BoxRecord> tracks{res(1, 5, 0, 0), res(2, 5, 2, 0), res(2, 6, 0, 0)};
  const auto r = evaluate(gt, tracks);
  EXPECT_EQ(r.mot.matches, 2);
  EXPECT_EQ(r.mot.id_switches, 0);
  EXPECT_EQ(r.mot.fp, 1);
  EXPECT_DOUBLE_EQ(r.mot.motp, 5.0 / 6.0);
  EXPECT_DOUBLE_EQ(r.mot.mota, 0.5);
}

// GT 1 over 5 frames; track 3 in frames 1, 2, 4; track 4 in frame 5. Frame 3 is missed.
// matches 4, fn 1; switches: 3 -> 4 at frame 5 (1); fragmentations: resumed at frame 4 (1);
// frame 5 continues the tracked run (no fragmentation). MOTA = 1 - (1 + 0 + 1) / 5 = 0.6.
// Tracked 4 of 5 frames = 80 % -> mostly tracked.
TEST(EvaluationMotScores, FragmentationAndSwitchAfterGap) {
  std::vector<BoxRecord> gt, tracks;
  for (int f = 1; f <= 5; ++f) gt.push_back(box(f, 1, 0, 0, 10, 10));
  for (int f : {1, 2, 4}) tracks.push_back(res(f, 3, 0, 0));
  tracks.push_back(res(5, 4, 0, 0));
  const auto r = evaluate(gt, tracks);
  EXPECT_EQ(r.mot.matches, 4);
  EXPECT_EQ(r.mot.fn, 1);
  EXPECT_EQ(r.mot.id_switches, 1);
  EXPECT_EQ(r.mot.fragmentations, 1);
  EXPECT_DOUBLE_EQ(r.mot.mota, 0.6);
  EXPECT_EQ(r.mot.mostly_tracked, 1);
  // IDF1: (1,3) = 3, (1,4) = 1 -> IDTP 3, IDFN 2, IDFP 1 -> 6 / (6 + 1 + 2) = 2/3.
  EXPECT_DOUBLE_EQ(r.mot.idf1, 2.0 / 3.0);
}

// IDF1 must maximise matched frames, not matched pairs: GT 1 with track 1 for 3 frames and
// track 2 for 1 frame, GT 2 with track 1 for 1 frame. Pairs 1-2 and 2-1 give IDTP 2; the
// single pair 1-1 gives 3.
TEST(EvaluationMotScores, IdentityMatchingMaximisesFramesNotPairs) {
  std::vector<BoxRecord> gt, tracks;
  for (int f = 1; f <= 3; ++f) {
    gt.push_back(box(f, 1, 0, 0, 10, 10));
    tracks.push_back(res(f, 1, 0, 0));
  }
  gt.push_back(box(4, 1, 0, 0, 10, 10));
  tracks.push_back(res(4, 2, 0, 0));
  gt.push_back(box(5, 2, 50, 0, 10, 10));
  tracks.push_back(res(5, 1, 50, 0));
  const auto r = evaluate(gt, tracks);
  EXPECT_EQ(r.mot.idtp, 3);
  EXPECT_EQ(r.mot.idfn, 2);
  EXPECT_EQ(r.mot.idfp, 2);
}

// One frame: considered GT at (0,0); a confidence-0 GT at (50,0) and a class-7 (static
// person) GT at (100,0) are ignore regions. Results: on the GT (TP); (51,0) and (100,0)
// match the ignore regions (dropped); (58,0) touches the first ignore region with IoU
// 20/180 (kept for IoU scores: FP; for the object scores it overlaps only an ignore region:
// not counted); (200,0) is a plain FP.
TEST(EvaluationIgnoreRegions, NotCountedAndResultsOnThemAreNotFalse) {
  const std::vector<BoxRecord> gt{box(1, 1, 0, 0, 10, 10), box(1, 2, 50, 0, 10, 10, 0.0),
                                  box(1, 3, 100, 0, 10, 10, 1.0, 7)};
  const std::vector<BoxRecord> results{res(1, 1, 0, 0), res(1, 2, 51, 0), res(1, 3, 100, 0), res(1, 4, 58, 0),
                                       res(1, 5, 200, 0)};
  const auto r = evaluate(gt, results);
  EXPECT_EQ(r.ignored_gt, 2);
  EXPECT_EQ(r.ignored_results, 2);
  EXPECT_EQ(r.detection.gt, 1);
  EXPECT_EQ(r.detection.detections, 3);
  EXPECT_EQ(r.detection.tp, 1);
  EXPECT_EQ(r.detection.fp, 2);
  EXPECT_EQ(r.objects.n_gt, 1);
  EXPECT_EQ(r.objects.n_detections, 2);
  EXPECT_EQ(r.objects.n_fp, 1);
  EXPECT_EQ(r.mot.gt, 1);
  EXPECT_EQ(r.mot.fp, 2);
  EXPECT_DOUBLE_EQ(r.mot.mota, 1.0 - 2.0);

  // Considering class 7 too turns that box into an object to find.
  EvaluationOptions o;
  o.classes = {1, 7};
  const auto r7 = evaluate(gt, results, o);
  EXPECT_EQ(r7.ignored_gt, 1);
  EXPECT_EQ(r7.detection.gt, 2);
  EXPECT_EQ(r7.detection.tp, 2);
}

// A result on a considered object is not taken away by an ignore box beside it: the
// dropping match runs over all GT at once.
TEST(EvaluationIgnoreRegions, ConsideredObjectKeepsItsResult) {
  const std::vector<BoxRecord> gt{box(1, 1, 0, 0, 10, 10), box(1, 2, 2, 0, 10, 10, 0.0)};
  // The result (1,0) has IoU 9/11 with the object and 9/11 with the ignore box; a second
  // result (3,0) fits the ignore box (IoU 9/11) better than the object (7/13).
  const auto r = evaluate(gt, {res(1, -1, 1, 0), res(1, -1, 3, 0)});
  EXPECT_EQ(r.detection.tp, 1);
  EXPECT_EQ(r.detection.fp, 0);
  EXPECT_EQ(r.ignored_results, 1);
}

// A result on a big ignore region that grazes a considered object belongs to the ignore
// region: g (0,0,10,20), ignore I (5,0,40,40); exact results on both. The one on I overlaps
// g by 100 and I by 1600 -> attributed to I and removed, so g's blob is its own box -> TP.
// (Attributing it to g would make g's blob 1700 px, covered by 200 < 850: partial.)
TEST(EvaluationIgnoreRegions, ResultOnIgnoreRegionDoesNotJoinABlob) {
  const std::vector<BoxRecord> gt{box(1, 1, 0, 0, 10, 20), box(1, 2, 5, 0, 40, 40, 0.0)};
  const auto r = evaluate(gt, {res(1, -1, 0, 0, 10, 20), res(1, -1, 5, 0, 40, 40)});
  EXPECT_EQ(r.objects.n_tp, 1);
  EXPECT_EQ(r.objects.n_detections, 1);
  EXPECT_EQ(r.objects.n_fp, 0);
  EXPECT_EQ(r.detection.tp, 1);
  EXPECT_EQ(r.detection.fp, 0);
  EXPECT_EQ(r.ignored_results, 1);
}

TEST(EvaluationEdgeCases, EmptyResults) {
  const std::vector<BoxRecord> gt{box(1, 1, 0, 0, 10, 10), box(2, 1, 0, 0, 10, 10)};
  const auto r = evaluate(gt, {});
  EXPECT_EQ(r.detection.tp, 0);
  EXPECT_EQ(r.detection.fn, 2);
  EXPECT_DOUBLE_EQ(r.detection.precision, 0.0);
  EXPECT_DOUBLE_EQ(r.detection.recall, 0.0);
  EXPECT_DOUBLE_EQ(r.detection.f1, 0.0);
  EXPECT_EQ(r.objects.n_fn, 2);
  EXPECT_DOUBLE_EQ(r.objects.fnr, 1.0);
  EXPECT_DOUBLE_EQ(r.objects.fdr, 0.0);
  ASSERT_TRUE(r.mot.computed);
  EXPECT_DOUBLE_EQ(r.mot.mota, 0.0);  // 1 - 2 / 2
  EXPECT_DOUBLE_EQ(r.mot.idf1, 0.0);
  EXPECT_EQ(r.mot.mostly_lost, 1);
}

TEST(EvaluationEdgeCases, EmptyGroundTruth) {
  const std::vector<BoxRecord> results{res(1, 1, 0, 0), res(1, 2, 20, 0)};
  // Default: only frames in the ground truth count, and there are none.
  const auto none = evaluate({}, results);
  EXPECT_EQ(none.frames, 0);
  EXPECT_EQ(none.results_outside, 2);
  EXPECT_EQ(none.detection.detections, 0);
  // Over the results' frames too: two false positives, rates with denominator 0 are 0.
  EvaluationOptions o;
  o.frames = FrameSelection::Union;
  const auto r = evaluate({}, results, o);
  EXPECT_EQ(r.frames, 1);
  EXPECT_EQ(r.detection.fp, 2);
  EXPECT_DOUBLE_EQ(r.detection.precision, 0.0);
  EXPECT_DOUBLE_EQ(r.detection.recall, 0.0);
  EXPECT_EQ(r.objects.n_fp, 2);
  EXPECT_DOUBLE_EQ(r.objects.fdr, 1.0);
  EXPECT_DOUBLE_EQ(r.objects.tpr, 0.0);
  EXPECT_DOUBLE_EQ(r.mot.mota, -1.0);  // 1 - 2 / max(1, 0)
}

// Ground truth for frames 1 and 5 only (like FBMS bear02); the tracker reports in 1..5.
TEST(EvaluationEdgeCases, SparseGroundTruthFrames) {
  const std::vector<BoxRecord> gt{box(1, 1, 0, 0, 10, 10), box(5, 1, 40, 0, 10, 10)};
  std::vector<BoxRecord> tracks;
  for (int f = 1; f <= 5; ++f) tracks.push_back(res(f, 1, (f - 1) * 10.0, 0));
  const auto r = evaluate(gt, tracks);
  EXPECT_EQ(r.frames, 2);
  EXPECT_EQ(r.results_outside, 3);
  EXPECT_EQ(r.detection.tp, 2);
  EXPECT_EQ(r.detection.fp, 0);
  EXPECT_DOUBLE_EQ(r.mot.mota, 1.0);
  EXPECT_DOUBLE_EQ(r.mot.idf1, 1.0);
  // Scoring every frame instead makes the unannotated ones false positives.
  EvaluationOptions o;
  o.frames = FrameSelection::Union;
  EXPECT_EQ(evaluate(gt, tracks, o).detection.fp, 3);
  o.frames = FrameSelection::List;
  o.frame_list = {5};
  const auto only5 = evaluate(gt, tracks, o);
  EXPECT_EQ(only5.frames, 1);
  EXPECT_EQ(only5.detection.tp, 1);
}

TEST(EvaluationEdgeCases, MixedIdsSkipMotAndDuplicateIdsAreRejected) {
  const std::vector<BoxRecord> gt{box(1, 1, 0, 0, 10, 10)};
  EXPECT_FALSE(evaluate(gt, {res(1, 3, 0, 0), res(1, -1, 20, 0)}).mot.computed);
  EXPECT_THROW((void)evaluate(gt, {res(1, 3, 0, 0), res(1, 3, 20, 0)}), InputError);
  EXPECT_THROW((void)evaluate({box(1, 1, 0, 0, 10, 10), box(1, 1, 20, 0, 10, 10)}, {}), InputError);
  EvaluationOptions bad;
  bad.iou = 0.0;
  EXPECT_THROW((void)evaluate(gt, {}, bad), ConfigError);
}

// Weights 0.1 (outside), 0.2 (in box A), 0.3 (outside), 0.4 (in both A and B: counted once)
// -> 0.6; unnormalised weights 1, 2, 3, 4 give the same share.
TEST(EvaluationParticlePrecision, ShareOfWeightInsideBoxes) {
  const std::vector<cv::Rect2d> boxes{{0, 0, 10, 10}, {5, 5, 10, 10}};
  std::vector<Particle> ps(4);
  ps[0] = {20, 20, 0, 0, 0.1f};
  ps[1] = {1, 1, 0, 0, 0.2f};
  ps[2] = {-1, 3, 0, 0, 0.3f};
  ps[3] = {7, 7, 0, 0, 0.4f};
  EXPECT_NEAR(weight_inside(ps, boxes), 0.6, 1e-6);
  for (std::size_t i = 0; i < ps.size(); ++i) ps[i].weight = static_cast<float>(i + 1);
  EXPECT_NEAR(weight_inside(ps, boxes), 0.6, 1e-6);
  EXPECT_DOUBLE_EQ(weight_inside({}, boxes), 0.0);
  EXPECT_DOUBLE_EQ(weight_inside(ps, {}), 0.0);
}

Warp translation(double tx, double ty) {
  Warp w = Warp::identity(WarpModelKind::Affine);
  w.params[2] = tx;
  w.params[5] = ty;
  w.H_cur_prev = cv::Matx33d(1, 0, tx, 0, 1, ty, 0, 0, 1);
  return w;
}

// Truth: identity for frames 2..5. Estimates: frame 2 shifted (3, 4) -> 5 px everywhere;
// frame 3 shifted (6, 8) -> 10 px, flagged not ok; frame 4 missing; frame 5 scales x by 1.1
// on a 13 x 1 image with step 4: grid x = 0, 4, 8, 12 -> errors 0, 0.4, 0.8, 1.2: mean 0.6,
// median 0.6, max 1.2. Over frames: means 5, 10, 0.6 -> mean 15.6 / 3, median 5; largest
// per-frame max 10.
TEST(EvaluationRegistrationError, GridErrorPerFrameAndOverall) {
  const std::vector<WarpSample> truth{{2, Warp::identity(), true}, {3, Warp::identity(), true},
                                      {4, Warp::identity(), true}, {5, Warp::identity(), true}};
  Warp scale = Warp::identity();
  scale.params[0] = 1.1;
  const std::vector<WarpSample> est{{2, translation(3, 4), true}, {3, translation(6, 8), false}, {5, scale, true}};
  const auto s = registration_error(truth, est, cv::Size(13, 1), 4);
  EXPECT_EQ(s.frames, 3);
  EXPECT_EQ(s.missing, 1);
  EXPECT_EQ(s.not_ok, 1);
  ASSERT_EQ(s.per_frame.size(), 3u);
  EXPECT_NEAR(s.per_frame[0].mean, 5.0, 1e-12);
  EXPECT_NEAR(s.per_frame[1].mean, 10.0, 1e-12);
  EXPECT_FALSE(s.per_frame[1].ok);
  EXPECT_EQ(s.per_frame[2].frame, 5);
  EXPECT_NEAR(s.per_frame[2].mean, 0.6, 1e-12);
  EXPECT_NEAR(s.per_frame[2].median, 0.6, 1e-12);
  EXPECT_NEAR(s.per_frame[2].max, 1.2, 1e-12);
  EXPECT_NEAR(s.mean, (5.0 + 10.0 + 0.6) / 3.0, 1e-12);
  EXPECT_NEAR(s.median, 5.0, 1e-12);
  EXPECT_NEAR(s.max, 10.0, 1e-12);
  EXPECT_THROW((void)registration_error(truth, est, cv::Size(0, 10), 4), ConfigError);
}

}  // namespace
}  // namespace egotrack

// ---- Against brute force ------------------------------------------------------------------

namespace egotrack {
namespace {

// Best (matches, total IoU) over all one-to-one matchings of gt[i..] to unused results.
std::pair<int, double> brute_match(const std::vector<cv::Rect2d>& gt, const std::vector<cv::Rect2d>& rs,
                                   std::size_t i, std::vector<char>& used) {
  if (i == gt.size()) return {0, 0.0};
  auto best = brute_match(gt, rs, i + 1, used);  // gt[i] unmatched
  for (std::size_t j = 0; j < rs.size(); ++j) {
    const double v = iou(gt[i], rs[j]);
    if (used[j] || v < 0.5) continue;
    used[j] = 1;
    auto sub = brute_match(gt, rs, i + 1, used);
    used[j] = 0;
    sub.first += 1;
    sub.second += v;
    if (sub.first > best.first || (sub.first == best.first && sub.second > best.second + 1e-12)) best = sub;
  }
  return best;
}

// Greedy: repeatedly take the pair of highest IoU (>= 0.5) among unused boxes.
int greedy_matches(const std::vector<cv::Rect2d>& gt, const std::vector<cv::Rect2d>& rs) {
  std::vector<char> ug(gt.size(), 0), ur(rs.size(), 0);
  int n = 0;
  for (;;) {
    double best = 0.5;
    int bi = -1, bj = -1;
    for (std::size_t i = 0; i < gt.size(); ++i) {
      for (std::size_t j = 0; j < rs.size(); ++j) {
        const double v = iou(gt[i], rs[j]);
        if (!ug[i] && !ur[j] && v >= best) best = v, bi = static_cast<int>(i), bj = static_cast<int>(j);
      }
    }
    if (bi < 0) return n;
    ug[static_cast<std::size_t>(bi)] = ur[static_cast<std::size_t>(bj)] = 1;
    ++n;
  }
}

// Random crowded frames (fixed seed): the Hungarian matching must find as many pairs, and as
// much total IoU, as exhaustive search.
TEST(EvaluationBruteForce, DetectionMatchingIsOptimal) {
  std::mt19937 rng(42);
  std::uniform_real_distribution<double> pos(0.0, 12.0), size(8.0, 14.0);
  std::uniform_int_distribution<int> count(0, 5);
  std::vector<BoxRecord> gt, results;
  int tp = 0, greedy_tp = 0;
  double iou_sum = 0.0;
  for (int f = 1; f <= 200; ++f) {
    std::vector<cv::Rect2d> g, r;
    for (int k = count(rng); k > 0; --k) {
      g.emplace_back(pos(rng), pos(rng) / 3.0, size(rng), size(rng));
      gt.push_back(box(f, static_cast<int>(g.size()), g.back().x, g.back().y, g.back().width, g.back().height));
    }
    for (int k = count(rng); k > 0; --k) {
      r.emplace_back(pos(rng), pos(rng) / 3.0, size(rng), size(rng));
      results.push_back(res(f, -1, r.back().x, r.back().y, r.back().width, r.back().height));
    }
    std::vector<char> used(r.size(), 0);
    const auto best = brute_match(g, r, 0, used);
    greedy_tp += greedy_matches(g, r);
    tp += best.first;
    iou_sum += best.second;
  }
  EvaluationOptions o;
  o.frames = FrameSelection::Union;
  const auto rep = evaluate(gt, results, o);
  ASSERT_GT(tp, 100);  // the case is not trivial...
  EXPECT_LT(greedy_tp, tp);  // ...and greedy matching by IoU would get it wrong
  EXPECT_EQ(rep.detection.tp, tp);
  EXPECT_NEAR(rep.detection.mean_iou * rep.detection.tp, iou_sum, 1e-9);
}

// Random identities (fixed seed): IDTP must equal the best over all one-to-one assignments of
// gt ids to track ids, found by exhaustive search.
TEST(EvaluationBruteForce, IdentityMatchingIsOptimal) {
  std::mt19937 rng(7);
  std::uniform_int_distribution<int> track_of(1, 5), coin(0, 3);
  for (int trial = 0; trial < 20; ++trial) {
    std::vector<BoxRecord> gt, tracks;
    std::map<std::pair<int, int>, int> together;  // (gt id, track id) -> frames matched
    for (int f = 1; f <= 12; ++f) {
      std::set<int> taken;
      for (int g = 1; g <= 4; ++g) {
        gt.push_back(box(f, g, 100.0 * g, 0, 10, 10));
        if (coin(rng) == 0) continue;  // missed
        const int t = track_of(rng);
        if (!taken.insert(t).second) continue;  // one box per track id and frame
        tracks.push_back(res(f, t, 100.0 * g + 1.0, 0));
        ++together[{g, t}];
      }
    }
    int best = 0;
    std::array<int, 5> perm{1, 2, 3, 4, 5};  // gt g gets track perm[g-1]; track perm[4] unused
    do {
      int sum = 0;
      for (int g = 1; g <= 4; ++g) {
        const auto it = together.find({g, perm[static_cast<std::size_t>(g - 1)]});
        if (it != together.end()) sum += it->second;
      }
      best = std::max(best, sum);
    } while (std::next_permutation(perm.begin(), perm.end()));
    const auto rep = evaluate(gt, tracks);
    EXPECT_EQ(rep.mot.idtp, best) << "trial " << trial;
  }
}
}  // namespace
}  // namespace egotrack

// ---- The command line -------------------------------------------------------------------

namespace egotrack {
namespace {

std::string slurp(const std::filesystem::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

void write_file(const std::filesystem::path& p, const std::string& text) {
  std::ofstream out(p);
  out << text;
}

// The ID-switch case of EvaluationMotScores.IdSwitchGivesKnownMotaAndIdf1 as files, plus a
// confidence-0 GT row with a result on it (dropped) and a result in a frame without GT.
TEST(EvaluationCli, JsonHasTheNumbers) {
  const auto dir = test::scratch("evaluation_cli_json");
  std::string gt, tracks;
  for (int f = 1; f <= 4; ++f) {
    gt += fmt::format("{},1,0,0,10,10,1,1,1\n{},2,50,0,10,10,1,1,1\n", f, f);
    tracks += fmt::format("{},{},0,0,10,10,1,-1,-1,-1\n{},9,50,0,10,10,1,-1,-1,-1\n", f, f <= 2 ? 7 : 8, f);
  }
  gt += "4,3,200,200,10,10,0,1,1\n";
  tracks += "4,10,100,100,10,10,1,-1,-1,-1\n4,11,200,200,10,10,1,-1,-1,-1\n9,12,0,0,10,10,1,-1,-1,-1\n";
  write_file(dir / "gt.txt", gt);
  write_file(dir / "tracks.txt", tracks);
  const auto out = dir / "out.json";
  ASSERT_EQ(test::run(fmt::format("'{}' eval --gt '{}' --tracks '{}' --json > '{}'", test::cli().string(),
                                  (dir / "gt.txt").string(), (dir / "tracks.txt").string(), out.string())),
            0);
  const auto j = nlohmann::json::parse(slurp(out));
  EXPECT_EQ(j["frames"], 4);
  EXPECT_EQ(j["ignored_gt"], 1);
  EXPECT_EQ(j["ignored_results"], 1);
  EXPECT_EQ(j["results_outside"], 1);
  EXPECT_EQ(j["detection"]["tp"], 8);
  EXPECT_EQ(j["detection"]["fp"], 1);
  EXPECT_DOUBLE_EQ(j["detection"]["precision"].get<double>(), 8.0 / 9.0);
  EXPECT_EQ(j["mot"]["id_switches"], 1);
  EXPECT_DOUBLE_EQ(j["mot"]["mota"].get<double>(), 0.75);
  EXPECT_DOUBLE_EQ(j["mot"]["idf1"].get<double>(), 12.0 / 17.0);
  EXPECT_EQ(j["objects"]["n_tp"], 8);
  EXPECT_EQ(j["objects"]["n_fp"], 1);
  EXPECT_FALSE(j.contains("per_frame"));

  // --boxes: same numbers for detection, MOT skipped with a note.
  ASSERT_EQ(test::run(fmt::format("'{}' eval --gt '{}' --boxes '{}' --json > '{}'", test::cli().string(),
                                  (dir / "gt.txt").string(), (dir / "tracks.txt").string(), out.string())),
            0);
  const auto b = nlohmann::json::parse(slurp(out));
  EXPECT_TRUE(b["mot"].is_null());
  EXPECT_TRUE(b.contains("mot_note"));
  EXPECT_EQ(b["detection"]["tp"], 8);

  // --per-frame adds the counts of each scored frame.
  ASSERT_EQ(test::run(fmt::format("'{}' eval --gt '{}' --tracks '{}' --json --per-frame > '{}'", test::cli().string(),
                                  (dir / "gt.txt").string(), (dir / "tracks.txt").string(), out.string())),
            0);
  const auto pf = nlohmann::json::parse(slurp(out));
  ASSERT_EQ(pf["per_frame"].size(), 4u);
  EXPECT_EQ(pf["per_frame"][2]["id_switches"], 1);
  EXPECT_EQ(pf["per_frame"][3]["fp"], 1);

  // The table form runs too and names the metrics.
  ASSERT_EQ(test::run(fmt::format("'{}' eval --gt '{}' --tracks '{}' --iou 0.4 > '{}'", test::cli().string(),
                                  (dir / "gt.txt").string(), (dir / "tracks.txt").string(), out.string())),
            0);
  const auto table = slurp(out);
  EXPECT_NE(table.find("MOTA"), std::string::npos);
  EXPECT_NE(table.find("IoU >= 0.40"), std::string::npos);
}

// Real MOT17 ground truth (with ignore rows and classes) scored against itself must be
// perfect on every metric; skipped when the shared data is absent.
TEST(EvaluationCli, Mot17GroundTruthAgainstItselfIsPerfect) {
  const auto data = test::shared_data_dir();
  if (data.empty() || !std::filesystem::is_directory(data / "mot17-mini")) GTEST_SKIP() << "no shared data";
  const auto dir = test::scratch("evaluation_cli_mot17");
  int sequences = 0;
  for (const auto& seq : std::filesystem::directory_iterator(data / "mot17-mini")) {
    const auto gt = seq.path() / "gt" / "gt.txt";
    if (!std::filesystem::exists(gt)) continue;
    const auto out = dir / "out.json";
    ASSERT_EQ(test::run(fmt::format("'{}' eval --gt '{}' --tracks '{}' --json > '{}'", test::cli().string(),
                                    gt.string(), gt.string(), out.string())),
              0);
    const auto j = nlohmann::json::parse(slurp(out));
    SCOPED_TRACE(seq.path().filename().string());
    EXPECT_GT(j["detection"]["gt"].get<int>(), 0);
    EXPECT_DOUBLE_EQ(j["detection"]["precision"].get<double>(), 1.0);
    EXPECT_DOUBLE_EQ(j["detection"]["recall"].get<double>(), 1.0);
    EXPECT_DOUBLE_EQ(j["objects"]["tpr"].get<double>(), 1.0);
    EXPECT_DOUBLE_EQ(j["objects"]["fdr"].get<double>(), 0.0);
    EXPECT_DOUBLE_EQ(j["mot"]["mota"].get<double>(), 1.0);
    EXPECT_DOUBLE_EQ(j["mot"]["motp"].get<double>(), 1.0);
    EXPECT_DOUBLE_EQ(j["mot"]["idf1"].get<double>(), 1.0);
    EXPECT_EQ(j["ignored_results"], j["ignored_gt"]);  // every ignore row's twin is dropped
    ++sequences;
  }
  EXPECT_GT(sequences, 0);
}

TEST(EvaluationCli, MissingFileFailsNamingIt) {
  const auto dir = test::scratch("evaluation_cli_missing");
  write_file(dir / "gt.txt", "1,1,0,0,10,10,1,1,1\n");
  const auto err = dir / "err.txt";
  const auto missing = dir / "no_such_tracks.txt";
  const int rc = test::run(fmt::format("'{}' eval --gt '{}' --tracks '{}' 2> '{}'", test::cli().string(),
                                       (dir / "gt.txt").string(), missing.string(), err.string()));
  EXPECT_NE(rc, 0);
  EXPECT_NE(slurp(err).find("no_such_tracks.txt"), std::string::npos) << slurp(err);
  // A track id twice in one frame is an error naming the results file.
  write_file(dir / "dup_tracks.txt", "1,4,0,0,10,10,1,-1,-1,-1\n1,4,20,0,10,10,1,-1,-1,-1\n");
  const int rc_dup = test::run(fmt::format("'{}' eval --gt '{}' --tracks '{}' 2> '{}'", test::cli().string(),
                                           (dir / "gt.txt").string(), (dir / "dup_tracks.txt").string(), err.string()));
  EXPECT_NE(rc_dup, 0);
  EXPECT_NE(slurp(err).find("dup_tracks.txt: frame 1 has id 4"), std::string::npos) << slurp(err);
  // A bad option value names the key.
  const int rc2 = test::run(fmt::format("'{}' eval --gt '{}' --tracks '{}' --iou 1.5 2> '{}'", test::cli().string(),
                                        (dir / "gt.txt").string(), (dir / "gt.txt").string(), err.string()));
  EXPECT_NE(rc2, 0);
  EXPECT_NE(slurp(err).find("iou"), std::string::npos) << slurp(err);
}

// Ego CSVs: truth identity; estimates shifted by (3, 4) in frame 2 and (6, 8) in frame 3
// -> 5 and 10 px at every grid point: mean 7.5, median 7.5, max 10.
TEST(EvaluationCli, RegistrationErrorFromEgoCsv) {
  const auto dir = test::scratch("evaluation_cli_ego");
  const std::string header = "frame,model,ok,inliers,rms,h11,h12,h13,h21,h22,h23,h31,h32,h33\n";
  write_file(dir / "gt.csv", header + "2,homography,1,0,0,1,0,0,0,1,0,0,0,1\n3,homography,1,0,0,1,0,0,0,1,0,0,0,1\n");
  write_file(dir / "est.csv", header + "2,homography,1,50,0.1,1,0,3,0,1,4,0,0,1\n3,homography,0,5,2,1,0,6,0,1,8,0,0,1\n");
  const auto out = dir / "out.json";
  ASSERT_EQ(test::run(fmt::format("'{}' eval --gt-ego '{}' --ego '{}' --size 64x48 --json > '{}'",
                                  test::cli().string(), (dir / "gt.csv").string(), (dir / "est.csv").string(),
                                  out.string())),
            0);
  const auto j = nlohmann::json::parse(slurp(out));
  EXPECT_EQ(j["registration"]["frames"], 2);
  EXPECT_EQ(j["registration"]["not_ok"], 1);
  EXPECT_NEAR(j["registration"]["mean"].get<double>(), 7.5, 1e-9);
  EXPECT_NEAR(j["registration"]["median"].get<double>(), 7.5, 1e-9);
  EXPECT_NEAR(j["registration"]["max"].get<double>(), 10.0, 1e-9);
  EXPECT_EQ(j["registration"]["per_frame"].size(), 2u);
}

}  // namespace
}  // namespace egotrack
