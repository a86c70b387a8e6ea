#pragma once
// Test-only helpers of the filter/cluster/track tests: a minimal ego-motion compensation
// (the library's own is the lead's; this one only has to be plainly right) and a runner
// that pushes a synthetic sequence through filter -> clusters -> tracks with the TRUE
// ego-motion, so what is measured is the tracking half of the pipeline.

#include <algorithm>
#include <filesystem>
#include <vector>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "egotrack/tracking/clustering.hpp"
#include "egotrack/tracker.hpp"
#include "egotrack/registration/estimator.hpp"
#include "egotrack/evaluation/metrics.hpp"
#include "egotrack/tracking/particle_model.hpp"
#include "egotrack/synthetic/planar_scene.hpp"
#include "egotrack/tracking/track_manager.hpp"

namespace egotrack::test {

/// I_d of seed 001 Eq. 6: |cur - prev warped onto cur| in [0, 1], blurred 3x3, values under
/// `noise_floor` zeroed, 0 outside the warped frame shrunk by `margin`.
inline MotionEvidence compensate_for_test(const Frame& prev, const Frame& cur, const Warp& warp_cur_prev,
                                          double noise_floor = 0.04, int margin = 4) {
  MotionEvidence ev;
  ev.frame = cur.index;
  ev.trusted = true;
  const cv::Mat H(warp_cur_prev.H_cur_prev);
  cv::Mat a, b;
  cv::GaussianBlur(prev.gray, a, {3, 3}, 0);
  cv::GaussianBlur(cur.gray, b, {3, 3}, 0);
  cv::warpPerspective(a, ev.warped_prev, H, cur.size(), cv::INTER_LINEAR, cv::BORDER_CONSTANT);
  cv::Mat ones(prev.size(), CV_8U, cv::Scalar(255));
  cv::warpPerspective(ones, ev.valid, H, cur.size(), cv::INTER_NEAREST, cv::BORDER_CONSTANT);
  // Erode with a zero border, so the frame's own edge is shrunk too (blur borders differ).
  if (margin > 0) cv::erode(ev.valid, ev.valid, cv::Mat(), {-1, -1}, margin, cv::BORDER_CONSTANT, cv::Scalar(0));
  cv::Mat d;
  cv::absdiff(b, ev.warped_prev, d);
  d.convertTo(ev.diff, CV_32F, 1.0 / 255.0);
  cv::threshold(ev.diff, ev.diff, noise_floor, 0.0, cv::THRESH_TOZERO);
  ev.diff.setTo(0.0f, ev.valid == 0);
  cv::integral(ev.diff, ev.integral, CV_64F);
  return ev;
}

/// What a run over a synthetic sequence measured.
struct SynthRun {
  double particle_precision = 0.0;  ///< Mean over frames >= settle of the weight in GT boxes.
  std::vector<double> precision_per_frame;
  EvaluationReport report;          ///< Confirmed tracks against the ground truth.
  std::vector<BoxRecord> results;
};

inline SynthRun run_synthetic(const SynthSequence& seq, const TrackerConfig& cfg, int settle = 5) {
  SynthRun run;
  auto filter = make_default_filter(cfg.filter);
  ParticleClusterer clusterer(cfg.cluster);
  TrackManager tracks(cfg.tracks);
  std::vector<Particle> particles;
  std::vector<Cluster> clusters;
  double sum = 0.0;
  int n = 0;
  for (std::size_t i = 1; i < seq.frames.size(); ++i) {
    const Frame& prev = seq.frames[i - 1];
    const Frame& cur = seq.frames[i];
    EgoMotion ego;
    ego.ok = true;
    ego.warp = seq.ego_truth[i - 1];
    const auto ev = compensate_for_test(prev, cur, ego.warp, cfg.compensation.noise_floor, cfg.compensation.margin);
    filter.step(ego, ev);
    to_particles(filter, particles);
    clusterer.cluster(particles, ev, clusters);
    tracks.update(clusters, ego, cur.index);
    for (const auto& t : tracks.confirmed()) run.results.push_back({cur.index, t.id, t.box, t.confidence, -1});
    std::vector<cv::Rect2d> gt;
    for (const auto& r : seq.ground_truth) {
      if (r.frame == cur.index) gt.push_back(r.box);
    }
    const double p = weight_inside(particles, gt);
    run.precision_per_frame.push_back(p);
    if (static_cast<int>(i) >= settle && !gt.empty()) sum += p, ++n;
  }
  run.particle_precision = n > 0 ? sum / n : 0.0;
  run.report = evaluate(seq.ground_truth, run.results);
  return run;
}

/// Runs estimator -> compensation -> filter -> clusters -> tracks over a folder of frames
/// (sorted by name), scaled by `scale`, against MOT ground truth scaled alike.
inline SynthRun run_folder(const std::filesystem::path& dir, const std::vector<BoxRecord>& gt_full, double scale,
                           const TrackerConfig& cfg, int settle = 5) {
  SynthRun run;
  std::vector<std::filesystem::path> files;
  for (const auto& e : std::filesystem::directory_iterator(dir)) {
    if (e.path().extension() == ".jpg" || e.path().extension() == ".png") files.push_back(e.path());
  }
  std::sort(files.begin(), files.end());
  auto estimator = make_estimator(cfg.ego);
  auto filter = make_default_filter(cfg.filter);
  ParticleClusterer clusterer(cfg.cluster);
  TrackManager tracks(cfg.tracks);
  std::vector<Particle> particles;
  std::vector<Cluster> clusters;
  std::vector<BoxRecord> gt;
  for (auto r : gt_full) {
    r.box = cv::Rect2d(r.box.x * scale, r.box.y * scale, r.box.width * scale, r.box.height * scale);
    gt.push_back(r);
  }
  Frame prev;
  double sum = 0.0;
  int n = 0;
  for (std::size_t i = 0; i < files.size(); ++i) {
    Frame f;
    f.index = static_cast<int>(i) + 1;
    f.color = cv::imread(files[i].string(), cv::IMREAD_COLOR);
    cv::resize(f.color, f.color, {}, scale, scale, cv::INTER_AREA);
    cv::cvtColor(f.color, f.gray, cv::COLOR_BGR2GRAY);
    if (i == 0) {
      prev = f;
      continue;
    }
    const EgoMotion ego = estimator->estimate(prev, f);
    auto ev = compensate_for_test(prev, f, ego.ok ? ego.warp : Warp::identity(), cfg.compensation.noise_floor,
                                  cfg.compensation.margin);
    ev.trusted = ego.ok;
    filter.step(ego, ev);
    to_particles(filter, particles);
    clusterer.cluster(particles, ev, clusters);
    tracks.update(clusters, ego, f.index);
    for (const auto& t : tracks.confirmed()) run.results.push_back({f.index, t.id, t.box, t.confidence, -1});
    std::vector<cv::Rect2d> boxes;
    for (const auto& r : gt) {
      if (r.frame == f.index) boxes.push_back(r.box);
    }
    if (!boxes.empty() && static_cast<int>(i) >= settle) sum += weight_inside(particles, boxes), ++n;
    prev = f;
  }
  run.particle_precision = n > 0 ? sum / n : 0.0;
  run.report = evaluate(gt, run.results);
  return run;
}

}  // namespace egotrack::test
