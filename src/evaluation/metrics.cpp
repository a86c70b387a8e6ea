#include "egotrack/evaluation/metrics.hpp"

#include <algorithm>
#include <map>
#include <set>
#include <unordered_map>
#include <utility>

#include <fmt/format.h>

#include "egotrack/core/assignment.hpp"
#include "egotrack/core/error.hpp"
#include "egotrack/core/statistics.hpp"
#include "egotrack/core/warp.hpp"

namespace egotrack {
namespace {

// IoU comparisons allow for rounding, as TrackEval does, so that a pair built to have IoU
// exactly at the threshold matches.
constexpr double kIouEps = 1e-12;
// Cost of a pair that may not match; solve_assignment never assigns costs >= kForbidden.
constexpr double kNoMatch = 1e9;
constexpr double kForbidden = 1e8;

// TrackEval's convention: denominators are clamped to at least 1, so an empty count gives 0.
double ratio(double num, double den) { return num / std::max(1.0, den); }

bool considered(const BoxRecord& r, const std::vector<int>& classes) {
  return r.confidence != 0.0 && std::find(classes.begin(), classes.end(), r.object_class) != classes.end();
}

/// Optimal one-to-one matching of rows (GT) to columns (results) with IoU >= thr: the
/// solver assigns as many pairs as possible, then minimises sum(1 - IoU).
/// Returns, for each GT, the result index or -1.
std::vector<int> match_iou(const std::vector<cv::Rect2d>& gt, const std::vector<cv::Rect2d>& res, double thr) {
  CostMatrix m;
  m.rows = static_cast<int>(gt.size());
  m.cols = static_cast<int>(res.size());
  m.cost.resize(gt.size() * res.size());
  for (std::size_t i = 0; i < gt.size(); ++i) {
    for (std::size_t j = 0; j < res.size(); ++j) {
      const double v = iou(gt[i], res[j]);
      m.cost[i * res.size() + j] = v >= thr - kIouEps ? 1.0 - v : kNoMatch;
    }
  }
  return solve_assignment(m, kForbidden);
}

/// One scored frame after splitting off ignore regions.
struct FrameData {
  int frame = 0;
  std::vector<cv::Rect2d> gt;        // considered GT
  std::vector<int> gt_ids;
  std::vector<cv::Rect2d> ignored;   // ignore regions
  std::vector<cv::Rect2d> res_all;   // every result row of the frame
  std::vector<cv::Rect2d> res;       // results not matched to an ignore region
  std::vector<int> res_ids;
};

std::vector<int> select_frames(const std::vector<BoxRecord>& gt, const std::vector<BoxRecord>& results,
                               const EvaluationOptions& options) {
  std::set<int> frames;
  switch (options.frames) {
    case FrameSelection::GroundTruth:
      for (const auto& r : gt) frames.insert(r.frame);
      break;
    case FrameSelection::Union:
      for (const auto& r : gt) frames.insert(r.frame);
      for (const auto& r : results) frames.insert(r.frame);
      break;
    case FrameSelection::List:
      frames.insert(options.frame_list.begin(), options.frame_list.end());
      break;
  }
  return {frames.begin(), frames.end()};
}

void check_unique_ids(const std::vector<int>& ids, int frame, const char* what) {
  std::vector<int> sorted = ids;
  std::sort(sorted.begin(), sorted.end());
  const auto dup = std::adjacent_find(sorted.begin(), sorted.end());
  if (dup != sorted.end()) {
    throw InputError(fmt::format("{}: frame {} has id {} more than once", what, frame, *dup));
  }
}

DetectionScores score_detections(const std::vector<FrameData>& frames, double thr, std::vector<FrameScores>& per_frame) {
  DetectionScores s;
  double iou_sum = 0.0;
  per_frame.assign(frames.size(), {});
  for (std::size_t k = 0; k < frames.size(); ++k) {
    const auto& f = frames[k];
    auto& pf = per_frame[k];
    const auto m = match_iou(f.gt, f.res, thr);
    pf.frame = f.frame;
    pf.gt = static_cast<int>(f.gt.size());
    pf.detections = static_cast<int>(f.res.size());
    for (std::size_t i = 0; i < m.size(); ++i) {
      if (m[i] < 0) continue;
      ++pf.tp;
      iou_sum += iou(f.gt[i], f.res[static_cast<std::size_t>(m[i])]);
    }
    pf.fp = pf.detections - pf.tp;
    pf.fn = pf.gt - pf.tp;
    s.gt += pf.gt;
    s.detections += pf.detections;
    s.tp += pf.tp;
  }
  s.fp = s.detections - s.tp;
  s.fn = s.gt - s.tp;
  s.precision = ratio(s.tp, s.detections);
  s.recall = ratio(s.tp, s.gt);
  s.f1 = ratio(2.0 * s.tp, s.gt + s.detections);
  s.mean_iou = ratio(iou_sum, s.tp);
  return s;
}

ObjectScores score_objects(const std::vector<FrameData>& frames, double omega_b, double omega_g) {
  ObjectScores s;
  // Per result: the GT box it overlaps most (largest intersection, ties to the higher IoU);
  // indices >= gt.size() are ignore regions; -1 when it overlaps none.
  std::vector<int> owner;
  std::vector<cv::Rect2d> blob;
  for (const auto& f : frames) {
    owner.assign(f.res_all.size(), -1);
    for (std::size_t j = 0; j < f.res_all.size(); ++j) {
      double best = 0.0, best_iou = 0.0;
      const std::size_t n = f.gt.size() + f.ignored.size();
      for (std::size_t i = 0; i < n; ++i) {
        const auto& g = i < f.gt.size() ? f.gt[i] : f.ignored[i - f.gt.size()];
        const double a = intersection_area(g, f.res_all[j]);
        if (a <= 0.0 || a < best) continue;
        const double v = iou(g, f.res_all[j]);
        if (a > best || v > best_iou) {
          best = a;
          best_iou = v;
          owner[j] = static_cast<int>(i);
        }
      }
    }
    for (std::size_t i = 0; i < f.gt.size(); ++i) {
      const auto& g = f.gt[i];
      ++s.n_gt;
      blob.clear();
      bool touched = false;
      for (std::size_t j = 0; j < f.res_all.size(); ++j) {
        if (owner[j] == static_cast<int>(i)) blob.push_back(f.res_all[j]);
        const bool on_ignored = owner[j] >= static_cast<int>(f.gt.size());  // removed from these scores
        if (!touched && !on_ignored && intersection_area(g, f.res_all[j]) > 0.0) touched = true;
      }
      if (!touched) {
        ++s.n_fn;  // "a GT box not overlapped by any detected object"
        continue;
      }
      // The detections attributed to g count together as one blob (Thoduka et al.'s multi-box TP).
      const double overlap = covered_area(g, blob);
      const double blob_area = union_area(blob);
      if (!blob.empty() && overlap > omega_b * blob_area && overlap > omega_g * box_area(g)) {
        ++s.n_tp;
      } else {
        ++s.n_partial;
      }
    }
    for (std::size_t j = 0; j < f.res_all.size(); ++j) {
      // A result on an ignore region is neither a detection of an object nor a false one.
      if (owner[j] >= static_cast<int>(f.gt.size())) continue;
      ++s.n_detections;
      if (owner[j] < 0) ++s.n_fp;
    }
  }
  s.tpr = ratio(s.n_tp, s.n_gt);
  s.fnr = ratio(s.n_fn, s.n_gt);
  s.fdr = ratio(s.n_fp, s.n_detections);
  return s;
}

MotScores score_mot(const std::vector<FrameData>& frames, double thr, std::vector<FrameScores>& per_frame) {
  MotScores s;
  s.computed = true;
  double iou_sum = 0.0;

  struct GtHistory {
    int last_match = -1;     // track id at the GT's previous match, -1 before the first
    bool tracked_prev = false;  // matched at its previous appearance
    int present = 0;
    int matched = 0;
  };
  std::map<int, GtHistory> history;
  std::set<int> track_ids;
  // Identity co-occurrence: frames in which GT id g and track id h overlap with IoU >= thr.
  std::map<std::pair<int, int>, int> together;
  std::map<int, int> gt_count, track_count;

  std::vector<int> gt_to_res;
  std::vector<char> res_used;
  std::vector<int> rest_gt, rest_res;
  for (std::size_t k = 0; k < frames.size(); ++k) {
    const auto& f = frames[k];
    const std::size_t ng = f.gt.size(), nr = f.res.size();
    s.gt += static_cast<int>(ng);
    s.detections += static_cast<int>(nr);
    for (int h : f.res_ids) {
      track_ids.insert(h);
      ++track_count[h];
    }
    for (std::size_t i = 0; i < ng; ++i) {
      ++gt_count[f.gt_ids[i]];
      for (std::size_t j = 0; j < nr; ++j) {
        if (iou(f.gt[i], f.res[j]) >= thr - kIouEps) ++together[{f.gt_ids[i], f.res_ids[j]}];
      }
    }

    // 1. Keep last correspondences that are still valid (CLEAR MOT's first step).
    gt_to_res.assign(ng, -1);
    res_used.assign(nr, 0);
    for (std::size_t i = 0; i < ng; ++i) {
      const auto it = history.find(f.gt_ids[i]);
      if (it == history.end() || it->second.last_match < 0) continue;
      for (std::size_t j = 0; j < nr; ++j) {
        if (!res_used[j] && f.res_ids[j] == it->second.last_match && iou(f.gt[i], f.res[j]) >= thr - kIouEps) {
          gt_to_res[i] = static_cast<int>(j);
          res_used[j] = 1;
          break;
        }
      }
    }
    // 2. Hungarian on the rest.
    rest_gt.clear();
    rest_res.clear();
    for (std::size_t i = 0; i < ng; ++i) {
      if (gt_to_res[i] < 0) rest_gt.push_back(static_cast<int>(i));
    }
    for (std::size_t j = 0; j < nr; ++j) {
      if (!res_used[j]) rest_res.push_back(static_cast<int>(j));
    }
    if (!rest_gt.empty() && !rest_res.empty()) {
      std::vector<cv::Rect2d> g, r;
      for (int i : rest_gt) g.push_back(f.gt[static_cast<std::size_t>(i)]);
      for (int j : rest_res) r.push_back(f.res[static_cast<std::size_t>(j)]);
      const auto m = match_iou(g, r, thr);
      for (std::size_t k = 0; k < m.size(); ++k) {
        if (m[k] >= 0) gt_to_res[static_cast<std::size_t>(rest_gt[k])] = rest_res[static_cast<std::size_t>(m[k])];
      }
    }

    // 3. Count.
    for (std::size_t i = 0; i < ng; ++i) {
      auto& h = history[f.gt_ids[i]];
      ++h.present;
      const int j = gt_to_res[i];
      if (j < 0) {
        h.tracked_prev = false;
        continue;
      }
      const int id = f.res_ids[static_cast<std::size_t>(j)];
      ++s.matches;
      ++h.matched;
      iou_sum += iou(f.gt[i], f.res[static_cast<std::size_t>(j)]);
      if (h.last_match >= 0 && h.last_match != id) {
        ++s.id_switches;
        ++per_frame[k].id_switches;
      }
      if (h.last_match >= 0 && !h.tracked_prev) ++s.fragmentations;
      h.last_match = id;
      h.tracked_prev = true;
    }
  }

  s.fp = s.detections - s.matches;
  s.fn = s.gt - s.matches;
  s.mota = 1.0 - static_cast<double>(s.fn + s.fp + s.id_switches) / std::max(1, s.gt);
  s.motp = ratio(iou_sum, s.matches);
  s.gt_ids = static_cast<int>(history.size());
  s.track_ids = static_cast<int>(track_ids.size());
  for (const auto& [id, h] : history) {
    const double share = ratio(h.matched, h.present);
    if (share >= 0.8) {
      ++s.mostly_tracked;
    } else if (share < 0.2) {
      ++s.mostly_lost;
    } else {
      ++s.partially_tracked;
    }
  }

  // IDF1: one-to-one GT id <-> track id assignment maximising the frames matched together.
  // Zero-overlap pairs cost the same as no pair, so a complete assignment minimising
  // C - together maximises IDTP (no gate: gating would favour more pairs over more frames).
  std::vector<int> gids, hids;
  for (const auto& [g, n] : gt_count) gids.push_back(g);
  for (const auto& [h, n] : track_count) hids.push_back(h);
  if (!gids.empty() && !hids.empty() && !together.empty()) {
    std::unordered_map<int, int> hcol;
    for (std::size_t j = 0; j < hids.size(); ++j) hcol[hids[j]] = static_cast<int>(j);
    std::unordered_map<int, int> grow;
    for (std::size_t i = 0; i < gids.size(); ++i) grow[gids[i]] = static_cast<int>(i);
    int most = 0;
    for (const auto& [k, n] : together) most = std::max(most, n);
    CostMatrix m;
    m.rows = static_cast<int>(gids.size());
    m.cols = static_cast<int>(hids.size());
    m.cost.assign(gids.size() * hids.size(), static_cast<double>(most));
    for (const auto& [k, n] : together) {
      m.cost[static_cast<std::size_t>(grow[k.first]) * hids.size() + static_cast<std::size_t>(hcol[k.second])] =
          static_cast<double>(most - n);
    }
    const auto a = solve_assignment(m, static_cast<double>(most) + 1.0);
    for (std::size_t i = 0; i < a.size(); ++i) {
      if (a[i] < 0) continue;
      const auto it = together.find({gids[i], hids[static_cast<std::size_t>(a[i])]});
      if (it != together.end()) s.idtp += it->second;
    }
  }
  s.idfn = s.gt - s.idtp;
  s.idfp = s.detections - s.idtp;
  s.idf1 = ratio(2.0 * s.idtp, 2.0 * s.idtp + s.idfp + s.idfn);
  s.idp = ratio(s.idtp, s.idtp + s.idfp);
  s.idr = ratio(s.idtp, s.idtp + s.idfn);
  return s;
}

}  // namespace

double union_area(std::span<const cv::Rect2d> boxes) {
  // Exact union by slabs between the sorted x edges: boxes per frame are few (tens), so
  // O(n^2 log n) is plenty and needs no approximation by rasterising.
  std::vector<double> xs;
  xs.reserve(boxes.size() * 2);
  for (const auto& b : boxes) {
    if (box_area(b) <= 0.0) continue;
    xs.push_back(b.x);
    xs.push_back(b.x + b.width);
  }
  std::sort(xs.begin(), xs.end());
  xs.erase(std::unique(xs.begin(), xs.end()), xs.end());
  double total = 0.0;
  std::vector<std::pair<double, double>> spans;
  for (std::size_t k = 0; k + 1 < xs.size(); ++k) {
    const double x0 = xs[k], x1 = xs[k + 1];
    spans.clear();
    for (const auto& b : boxes) {
      if (box_area(b) > 0.0 && b.x <= x0 && b.x + b.width >= x1) spans.emplace_back(b.y, b.y + b.height);
    }
    if (spans.empty()) continue;
    std::sort(spans.begin(), spans.end());
    double covered = 0.0, lo = spans[0].first, hi = spans[0].second;
    for (const auto& [a, b] : spans) {
      if (a > hi) {
        covered += hi - lo;
        lo = a;
        hi = b;
      } else {
        hi = std::max(hi, b);
      }
    }
    covered += hi - lo;
    total += covered * (x1 - x0);
  }
  return total;
}

double covered_area(const cv::Rect2d& region, std::span<const cv::Rect2d> boxes) {
  std::vector<cv::Rect2d> clipped;
  clipped.reserve(boxes.size());
  for (const auto& b : boxes) {
    const double x0 = std::max(region.x, b.x), y0 = std::max(region.y, b.y);
    const double x1 = std::min(region.x + region.width, b.x + b.width);
    const double y1 = std::min(region.y + region.height, b.y + b.height);
    if (x1 > x0 && y1 > y0) clipped.emplace_back(x0, y0, x1 - x0, y1 - y0);
  }
  return union_area(clipped);
}

EvaluationReport evaluate(const std::vector<BoxRecord>& gt, const std::vector<BoxRecord>& results,
                          const EvaluationOptions& options) {
  validate(static_cast<const EvaluationConfig&>(options));
  EvaluationReport report;
  const auto frame_numbers = select_frames(gt, results, options);
  report.frames = static_cast<int>(frame_numbers.size());
  const bool tracked = std::all_of(results.begin(), results.end(), [](const auto& r) { return r.id >= 0; });

  std::unordered_map<int, std::size_t> slot;
  std::vector<FrameData> frames(frame_numbers.size());
  for (std::size_t k = 0; k < frame_numbers.size(); ++k) {
    frames[k].frame = frame_numbers[k];
    slot[frame_numbers[k]] = k;
  }
  for (const auto& r : gt) {
    const auto it = slot.find(r.frame);
    if (it == slot.end()) continue;
    auto& f = frames[it->second];
    if (considered(r, options.classes)) {
      f.gt.push_back(r.box);
      f.gt_ids.push_back(r.id);
    } else {
      f.ignored.push_back(r.box);
      ++report.ignored_gt;
    }
  }
  for (const auto& r : results) {
    const auto it = slot.find(r.frame);
    if (it == slot.end()) {
      ++report.results_outside;
      continue;
    }
    auto& f = frames[it->second];
    f.res_all.push_back(r.box);
    f.res_ids.push_back(r.id);
  }

  // Drop results that an ignore region claims: one joint matching against all GT of the frame
  // (TrackEval's preprocessing), so an ignore box takes a result only where that is the better
  // assignment overall, not merely because it overlaps.
  std::vector<cv::Rect2d> all_gt;
  for (auto& f : frames) {
    check_unique_ids(f.gt_ids, f.frame, "ground truth");
    if (tracked) check_unique_ids(f.res_ids, f.frame, "results");
    std::vector<int> ids = std::move(f.res_ids);
    f.res_ids.clear();
    if (f.ignored.empty()) {
      f.res = f.res_all;
      f.res_ids = std::move(ids);
      continue;
    }
    all_gt = f.gt;
    all_gt.insert(all_gt.end(), f.ignored.begin(), f.ignored.end());
    const auto m = match_iou(all_gt, f.res_all, options.iou);
    std::vector<char> dropped(f.res_all.size(), 0);
    for (std::size_t i = f.gt.size(); i < m.size(); ++i) {
      if (m[i] >= 0) dropped[static_cast<std::size_t>(m[i])] = 1;
    }
    for (std::size_t j = 0; j < f.res_all.size(); ++j) {
      if (dropped[j]) {
        ++report.ignored_results;
        continue;
      }
      f.res.push_back(f.res_all[j]);
      f.res_ids.push_back(ids[j]);
    }
  }

  report.detection = score_detections(frames, options.iou, report.per_frame);
  report.objects = score_objects(frames, options.omega_b, options.omega_g);
  if (tracked) report.mot = score_mot(frames, options.iou, report.per_frame);
  return report;
}

double weight_inside(std::span<const Particle> particles, const std::vector<cv::Rect2d>& gt_boxes) {
  double total = 0.0, inside = 0.0;
  for (const auto& p : particles) {
    total += p.weight;
    const cv::Point2d q(p.x, p.y);
    if (std::any_of(gt_boxes.begin(), gt_boxes.end(), [&](const cv::Rect2d& b) { return b.contains(q); })) {
      inside += p.weight;
    }
  }
  return total > 0.0 ? inside / total : 0.0;
}

RegistrationScores registration_error(std::span<const WarpSample> truth, std::span<const WarpSample> estimate,
                                      cv::Size size, int step) {
  if (size.width <= 0 || size.height <= 0) {
    throw ConfigError(fmt::format("eval.size ({}x{}) must be positive", size.width, size.height));
  }
  if (step < 1) throw ConfigError(fmt::format("eval.grid_step ({}) must be at least 1", step));

  // Mean and median are warp.hpp's, so the numbers agree with the registration benchmarks;
  // warp.hpp has no max, taken here over the same grid p = (i step, j step).
  std::vector<cv::Point2d> grid;
  for (int y = 0; y < size.height; y += step) {
    for (int x = 0; x < size.width; x += step) grid.emplace_back(x, y);
  }

  std::map<int, const WarpSample*> est;
  for (const auto& e : estimate) est[e.frame] = &e;
  RegistrationScores s;
  std::map<int, const WarpSample*> gt;
  for (const auto& t : truth) gt[t.frame] = &t;
  for (const auto& [frame, t] : gt) {
    const auto it = est.find(frame);
    if (it == est.end()) {
      ++s.missing;
      continue;
    }
    FrameRegistrationError e;
    e.frame = frame;
    e.ok = it->second->ok;
    const Warp& w_est = it->second->warp;
    const Warp& w_true = t->warp;
    e.mean = mean_grid_error(w_est, w_true, size, step);
    e.median = median_grid_error(w_est, w_true, size, step);
    for (const auto& p : grid) e.max = std::max(e.max, cv::norm(w_est.map(p) - w_true.map(p)));
    if (!e.ok) ++s.not_ok;
    s.per_frame.push_back(e);
  }
  s.frames = static_cast<int>(s.per_frame.size());
  if (s.frames > 0) {
    std::vector<double> means;
    for (const auto& e : s.per_frame) {
      means.push_back(e.mean);
      s.max = std::max(s.max, e.max);
    }
    double sum = 0.0;
    for (double m : means) sum += m;
    s.mean = sum / static_cast<double>(means.size());
    s.median = median(means);
  }
  return s;
}

}  // namespace egotrack
