// egotrack stereo-eval DIR: runs the stages of Min & Huang's stereo residual flow over a stereo
// sequence written by `egotrack synth --scene 3d --stereo` and scores each against the ground truth
// there: disparity (disparity/), mixed flow and visual odometry (camera_gt.csv), the residual-flow
// evidence (masks/), and the time of each stage.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "cli.hpp"
#include "cli_common.hpp"
#include "egotrack/config.hpp"
#include "egotrack/core/error.hpp"
#include "egotrack/evaluation/stereo_eval.hpp"

namespace egotrack::cli {
namespace {

/// What `egotrack stereo-eval` is given: the sequence, its rig, what to print.
struct StereoEvalOptions {
  std::string dir;
  std::string right, calib;
  ConfigOptions config;
  SequenceOptions sequence;
  bool per_frame = false;
  bool json_out = false;
  bool gt_disparity = false;  // run on the true disparity instead of SGBM
  std::string images;  // write a panel per frame here
};

/// Left frame | disparity | residual evidence, side by side (colour maps), for looking at.
void write_panel(const fs::path& path, const Frame& left, const StereoResult& s, int max_disparity) {
  cv::Mat disp8, disp_c, ev8, ev_c;
  s.disparity.convertTo(disp8, CV_8U, 255.0 / std::max(1, max_disparity));
  cv::applyColorMap(disp8, disp_c, cv::COLORMAP_TURBO);
  disp_c.setTo(cv::Scalar::all(0), s.disparity <= 0);
  if (s.evidence) {
    s.evidence->diff.convertTo(ev8, CV_8U, 255.0);
    cv::applyColorMap(ev8, ev_c, cv::COLORMAP_INFERNO);
    ev_c.setTo(cv::Scalar(80, 0, 0), s.evidence->valid == 0);
  } else {
    ev_c = cv::Mat::zeros(left.size(), CV_8UC3);
  }
  cv::Mat boxes = left.color.clone();
  for (const auto& b : s.boxes) cv::rectangle(boxes, b, cv::Scalar(0, 255, 0), 2);
  cv::Mat panel;
  cv::hconcat(std::vector<cv::Mat>{boxes, disp_c, ev_c}, panel);
  cv::imwrite(path.string(), panel);
}

json summary_of(const std::vector<double>& v) {
  const SampleSummary s = summarize(v);
  return {{"median", s.median}, {"mean", s.mean}, {"max", s.max}, {"n", s.n}};
}

void run_stereo_eval(const StereoEvalOptions& o) {
  const Config config = o.config.load();
  StereoEvalInput input;
  input.dir = o.dir;
  input.right = o.right;
  input.calib = o.calib;
  input.frames = o.sequence.frame_options(true);
  input.gt_disparity = o.gt_disparity;
  StereoFrameCallback draw;
  if (!o.images.empty()) {
    fs::create_directories(o.images);
    draw = [&](const Frame& left, const StereoResult& s) {
      write_panel(fs::path(o.images) / fmt::format("frame_{:06d}.png", left.index), left, s, config.stereo.num_disparities);
    };
  }
  const StereoEvaluation e = evaluate_stereo(input, config.stereo, draw);

  json per_frame = json::array();
  for (const StereoFrameScore& f : e.per_frame) {
    json row{{"frame", f.frame}, {"ok", f.ok}, {"points", f.points}, {"inliers", f.inliers}};
    if (f.scored_motion) {
      row["V"] = {f.motion.V[0], f.motion.V[1], f.motion.V[2]};
      row["W"] = {f.motion.W[0], f.motion.W[1], f.motion.W[2]};
      row["V_true"] = {f.truth.V[0], f.truth.V[1], f.truth.V[2]};
      row["W_true"] = {f.truth.W[0], f.truth.W[1], f.truth.W[2]};
      row["translation_error"] = f.translation_error;
      row["rotation_error_deg"] = f.rotation_error_deg;
      row["ego_flow_error"] = f.ego_flow_error;
    }
    row["disparity_mae"] = f.disparity_mae;
    row["flow_epe"] = f.flow_epe;
    per_frame.push_back(row);
  }
  const StereoTimes ms = e.mean_times();
  const double total_ms = ms.total();
  auto mean = [](const std::vector<double>& v) { return summarize(v).mean; };
  json out{{"sequence", input.dir.string()},
           {"frames", e.frames},
           {"disparity", {{"mean_abs", mean(e.disparity_mae)}, {"bad1", mean(e.disparity_bad1)},
                          {"density", mean(e.disparity_density)}}},
           {"flow", {{"method", std::string(to_string(config.stereo.flow))}, {"epe_mean", mean(e.flow_epe_mean)},
                     {"epe_median", summarize(e.flow_epe_median).median}}},
           {"odometry", {{"ok", e.ok}, {"steps", e.steps}, {"translation_error", summary_of(e.translation_error)},
                         {"rotation_error_deg", summary_of(e.rotation_error_deg)},
                         {"rotation_error", summary_of(e.rotation_error)},
                         {"ego_flow_error", summary_of(e.ego_flow_error)}, {"inlier_share", mean(e.inlier_share)},
                         {"within_4pct", e.within_4pct()}}},
           {"evidence", {{"mean_objects", mean(e.evidence_objects)}, {"mean_background", mean(e.evidence_background)},
                         {"lit_objects", mean(e.lit_objects)}, {"lit_background", mean(e.lit_background)}}},
           {"ms", {{"disparity", ms.disparity}, {"flow", ms.flow}, {"odometry", ms.odometry}, {"residual", ms.residual},
                   {"segmentation", ms.segmentation}, {"total", total_ms}}},
           {"fps", total_ms > 0 ? 1000.0 / total_ms : 0.0}};
  if (o.per_frame) out["per_frame"] = per_frame;
  if (o.json_out) {
    fmt::print("{}\n", out.dump(2));
    return;
  }
  const SampleSummary t = summarize(e.translation_error), rd = summarize(e.rotation_error_deg),
                      rr = summarize(e.rotation_error), ef = summarize(e.ego_flow_error);
  fmt::print("{}: {} frames, {}x{}, baseline {} m\n", input.dir.string(), e.frames, e.calib.image_size.width,
             e.calib.image_size.height, e.calib.baseline);
  fmt::print("disparity (SGBM)   mean abs {:.3f} px, bad > 1 px {:.1f}%, density {:.1f}%\n", mean(e.disparity_mae),
             100 * mean(e.disparity_bad1), 100 * mean(e.disparity_density));
  fmt::print("mixed flow ({})    background end-point error mean {:.3f} px, median {:.3f} px\n",
             to_string(config.stereo.flow), mean(e.flow_epe_mean), summarize(e.flow_epe_median).median);
  fmt::print("odometry           ok {}/{}; |dV|/|V| median {:.2f}% mean {:.2f}% max {:.2f}%\n", e.ok, e.steps,
             100 * t.median, 100 * t.mean, 100 * t.max);
  fmt::print("                   |dW| median {:.4f} mean {:.4f} max {:.4f} deg/frame; |dW|/|W| median {:.2f}% (n {})\n",
             rd.median, rd.mean, rd.max, 100 * rr.median, rr.n);
  fmt::print("                   frames ok and within 4 %: {:.1f}%\n", 100.0 * e.within_4pct());
  fmt::print("                   ego-flow error median {:.2f}% mean {:.2f}% max {:.2f}%; inlier share {:.2f}\n",
             100 * ef.median, 100 * ef.mean, 100 * ef.max, mean(e.inlier_share));
  fmt::print("evidence           mean on objects {:.3f}, background {:.4f}; lit (> 0) objects {:.1f}%, background {:.2f}%\n",
             mean(e.evidence_objects), mean(e.evidence_background), 100 * mean(e.lit_objects),
             100 * mean(e.lit_background));
  fmt::print("ms per frame       disparity {:.1f}, flow {:.1f}, odometry {:.1f}, residual {:.1f}, segmentation {:.1f}; "
             "total {:.1f} ({:.1f} frames/s)\n",
             ms.disparity, ms.flow, ms.odometry, ms.residual, ms.segmentation, total_ms,
             total_ms > 0 ? 1000.0 / total_ms : 0.0);
  if (o.per_frame) {
    for (const auto& row : per_frame) fmt::print("{}\n", row.dump());
  }
}

void setup(CLI::App& app) {
  auto o = std::make_shared<StereoEvalOptions>();
  auto* cmd = app.add_subcommand(
      "stereo-eval", "Score the stages of Min & Huang's stereo residual flow (disparity, flow, odometry, evidence) "
                     "on a synth --stereo sequence");
  cmd->add_option("DIR", o->dir, "Folder written by 'egotrack synth --scene 3d --stereo'")->required();
  cmd->add_option("--right", o->right, "Right frames (default DIR/right)");
  cmd->add_option("--stereo-calib", o->calib, "Stereo calibration (default DIR/calib.yaml)");
  add_config_options(*cmd, o->config, "stereo.flow=farneback");
  cmd->add_flag("--per-frame", o->per_frame, "Also list every frame (JSON lines)");
  cmd->add_option("--images", o->images, "Write a panel per frame here (Min & Huang's boxes | disparity | evidence)");
  cmd->add_flag("--gt-disparity", o->gt_disparity, "Use the true disparity (disparity/) instead of SGBM");
  cmd->add_flag("--json", o->json_out, "Print one JSON object instead of the summary");
  add_sequence_options(*cmd, o->sequence);
  cmd->callback([o] { run_stereo_eval(*o); });
}

const bool registered = register_command(45, setup);

}  // namespace
}  // namespace egotrack::cli
