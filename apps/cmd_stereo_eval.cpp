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
#include "config_file.hpp"
#include "egotrack/core/error.hpp"
#include "egotrack/core/statistics.hpp"
#include "egotrack/io/frame_sequence.hpp"
#include "egotrack/stereo/residual_flow.hpp"
#include "egotrack/stereo/disparity.hpp"
#include "egotrack/io/calibration.hpp"
#include "egotrack/io/ground_truth.hpp"
#include "egotrack/stereo/odometry.hpp"
#include "egotrack/stereo/pipeline.hpp"

namespace egotrack::cli {
namespace {

namespace fs = std::filesystem;
using json = nlohmann::json;

struct StereoEvalOptions {
  std::string dir;
  std::string right, calib;
  std::string config_file;
  std::vector<std::string> sets;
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

double median(std::vector<double> v) { return egotrack::median(v); }  // of a copy: callers keep the order
double mean(const std::vector<double>& v) {
  double s = 0;
  for (double x : v) s += x;
  return v.empty() ? 0.0 : s / static_cast<double>(v.size());
}
double maximum(const std::vector<double>& v) { return v.empty() ? 0.0 : *std::max_element(v.begin(), v.end()); }

json summary_of(const std::vector<double>& v) {
  return {{"median", median(v)}, {"mean", mean(v)}, {"max", maximum(v)}, {"n", v.size()}};
}

std::string frame_file(int index) { return fmt::format("frame_{:06d}.png", index); }

void run_stereo_eval(const StereoEvalOptions& o) {
  const fs::path dir(o.dir);
  if (!fs::is_directory(dir)) throw InputError(fmt::format("{}: no such folder", dir.string()));
  const fs::path right_dir = o.right.empty() ? dir / "right" : fs::path(o.right);
  const fs::path calib_path = o.calib.empty() ? dir / "calib.yaml" : fs::path(o.calib);
  const StereoCalib calib = read_stereo_calib(calib_path);
  const AppConfig config = load_effective_config(o.config_file, o.sets);
  const std::vector<CameraPose> poses = read_camera_gt_csv(dir / "camera_gt.csv");
  auto pose_of = [&](int index) -> const CameraPose& {
    for (const auto& p : poses) {
      if (p.frame == index) return p;
    }
    throw InputError(fmt::format("{}: no pose for frame {}", (dir / "camera_gt.csv").string(), index));
  };

  FrameSequence left(dir, o.sequence.frame_options(true));
  if (!fs::exists(right_dir)) throw InputError(fmt::format("{}: no such file or folder (right frames)", right_dir.string()));
  FrameSequence right(right_dir, o.sequence.frame_options(true));
  if (left.size() != right.size()) {
    throw InputError(fmt::format("{}: {} right frames, but {} has {} left frames", right_dir.string(), right.size(),
                                 dir.string(), left.size()));
  }
  StereoPipeline pipeline(config.stereo, calib);

  std::vector<double> d_mae, d_bad, d_density, epe_mean, epe_median, e_t, e_r, e_r_deg, e_flow, ev_obj, ev_bg,
      hit_obj, hit_bg, inlier_share;
  StereoTimes times;
  int frames = 0, steps = 0, ok = 0;
  json per_frame = json::array();
  cv::Mat gt_flow, gt_valid, est_flow, est_valid;
  std::vector<double> errs;
  std::optional<Frame> prev_left;
  while (auto l = left.next()) {
    auto r = right.next();
    if (!r) throw InputError(fmt::format("{}: no right frame for left frame {}", right_dir.string(), l->index));
    const fs::path gt_path = dir / "disparity" / frame_file(l->index);
    const cv::Mat gt_disp = read_disparity_png(gt_path);
    const StereoResult& s = o.gt_disparity ? pipeline.process(*l, gt_disp) : pipeline.process(*l, *r);
    ++frames;
    cv::Mat mask = cv::imread((dir / "masks" / frame_file(l->index)).string(), cv::IMREAD_GRAYSCALE);
    if (mask.empty()) throw InputError(fmt::format("{}: cannot read the mask", (dir / "masks" / frame_file(l->index)).string()));
    const DisparityError de = disparity_error(s.disparity, gt_disp);
    d_mae.push_back(de.mean_abs);
    d_bad.push_back(de.bad1);
    d_density.push_back(de.density);
    times.disparity += s.times.disparity;
    if (s.first) {
      prev_left = *l;
      continue;
    }
    ++steps;
    times.flow += s.times.flow;
    times.odometry += s.times.odometry;
    times.residual += s.times.residual;
    times.segmentation += s.times.segmentation;

    const StereoMotion truth = motion_between(pose_of(prev_left->index), pose_of(l->index));
    // Mixed-flow error on the static background, against the flow the true motion and the true
    // depth give (pixels whose source lies in the previous frame).
    predict_ego_flow(truth, calib, gt_disp, gt_flow, gt_valid);
    errs.clear();
    const double w = l->size().width - 1, h = l->size().height - 1;
    for (int y = 0; y < gt_flow.rows; ++y) {
      const cv::Vec2f* g = gt_flow.ptr<cv::Vec2f>(y);
      const cv::Vec2f* f = s.flow.ptr<cv::Vec2f>(y);
      const uchar* v = gt_valid.ptr<uchar>(y);
      const uchar* m = mask.ptr<uchar>(y);
      for (int x = 0; x < gt_flow.cols; ++x) {
        if (!v[x] || m[x]) continue;
        const double px = x + g[x][0], py = y + g[x][1];
        if (px < 0 || py < 0 || px > w || py > h) continue;
        errs.push_back(std::hypot(f[x][0] - g[x][0], f[x][1] - g[x][1]));
      }
    }
    epe_mean.push_back(mean(errs));
    epe_median.push_back(median(errs));

    json row{{"frame", l->index}, {"ok", s.motion.ok}, {"points", s.motion.points}, {"inliers", s.motion.inliers}};
    if (s.motion.ok) {
      ++ok;
      const MotionError me = motion_error(s.motion, truth);
      e_t.push_back(me.translation);
      e_r_deg.push_back(me.rotation_deg);
      if (cv::norm(truth.W) * 180.0 / CV_PI >= 0.1) e_r.push_back(me.rotation);
      inlier_share.push_back(s.motion.points > 0 ? static_cast<double>(s.motion.inliers) / s.motion.points : 0.0);
      // Ego-flow error: both motions through the true depth, relative to the true ego flow.
      predict_ego_flow(s.motion, calib, gt_disp, est_flow, est_valid);
      double num = 0, den = 0;
      for (int y = 0; y < gt_flow.rows; ++y) {
        const cv::Vec2f* g = gt_flow.ptr<cv::Vec2f>(y);
        const cv::Vec2f* e = est_flow.ptr<cv::Vec2f>(y);
        const uchar* v = gt_valid.ptr<uchar>(y);
        const uchar* ve = est_valid.ptr<uchar>(y);
        for (int x = 0; x < gt_flow.cols; ++x) {
          if (!v[x] || !ve[x]) continue;
          num += std::hypot(e[x][0] - g[x][0], e[x][1] - g[x][1]);
          den += std::hypot(g[x][0], g[x][1]);
        }
      }
      e_flow.push_back(den > 0 ? num / den : 0.0);
      row["V"] = {s.motion.V[0], s.motion.V[1], s.motion.V[2]};
      row["W"] = {s.motion.W[0], s.motion.W[1], s.motion.W[2]};
      row["V_true"] = {truth.V[0], truth.V[1], truth.V[2]};
      row["W_true"] = {truth.W[0], truth.W[1], truth.W[2]};
      row["translation_error"] = me.translation;
      row["rotation_error_deg"] = me.rotation_deg;
      row["ego_flow_error"] = e_flow.back();
    }
    // Evidence on the objects against the background, inside the valid region.
    if (s.evidence) {
      double so = 0, sb = 0;
      long long no = 0, nb = 0, ho = 0, hb = 0;
      for (int y = 0; y < mask.rows; ++y) {
        const float* d = s.evidence->diff.ptr<float>(y);
        const uchar* v = s.evidence->valid.ptr<uchar>(y);
        const uchar* m = mask.ptr<uchar>(y);
        for (int x = 0; x < mask.cols; ++x) {
          if (!v[x]) continue;
          if (m[x]) {
            so += d[x], ++no, ho += d[x] > 0;
          } else {
            sb += d[x], ++nb, hb += d[x] > 0;
          }
        }
      }
      if (no > 0) ev_obj.push_back(so / static_cast<double>(no)), hit_obj.push_back(static_cast<double>(ho) / static_cast<double>(no));
      if (nb > 0) ev_bg.push_back(sb / static_cast<double>(nb)), hit_bg.push_back(static_cast<double>(hb) / static_cast<double>(nb));
    }
    if (!o.images.empty()) {
      fs::create_directories(o.images);
      write_panel(fs::path(o.images) / frame_file(l->index), *l, s, config.stereo.num_disparities);
    }
    row["disparity_mae"] = de.mean_abs;
    row["flow_epe"] = epe_mean.back();
    per_frame.push_back(row);
    prev_left = *l;
  }
  auto ms = [&](double total, int n) { return n > 0 ? total / n : 0.0; };
  const double total_ms = ms(times.disparity, frames) + ms(times.flow + times.odometry + times.residual + times.segmentation, steps);
  json out{{"sequence", dir.string()},
           {"frames", frames},
           {"disparity", {{"mean_abs", mean(d_mae)}, {"bad1", mean(d_bad)}, {"density", mean(d_density)}}},
           {"flow", {{"method", std::string(to_string(config.stereo.flow))}, {"epe_mean", mean(epe_mean)},
                     {"epe_median", median(epe_median)}}},
           {"odometry", {{"ok", ok}, {"steps", steps}, {"translation_error", summary_of(e_t)},
                         {"rotation_error_deg", summary_of(e_r_deg)}, {"rotation_error", summary_of(e_r)},
                         {"ego_flow_error", summary_of(e_flow)}, {"inlier_share", mean(inlier_share)},
                         {"within_4pct", steps > 0 ? static_cast<double>(std::count_if(e_t.begin(), e_t.end(),
                                                                   [](double e) { return e < 0.04; })) / steps
                                                   : 0.0}}},
           {"evidence", {{"mean_objects", mean(ev_obj)}, {"mean_background", mean(ev_bg)},
                         {"lit_objects", mean(hit_obj)}, {"lit_background", mean(hit_bg)}}},
           {"ms", {{"disparity", ms(times.disparity, frames)}, {"flow", ms(times.flow, steps)},
                   {"odometry", ms(times.odometry, steps)}, {"residual", ms(times.residual, steps)},
                   {"segmentation", ms(times.segmentation, steps)}, {"total", total_ms}}},
           {"fps", total_ms > 0 ? 1000.0 / total_ms : 0.0}};
  if (o.per_frame) out["per_frame"] = per_frame;
  if (o.json_out) {
    fmt::print("{}\n", out.dump(2));
    return;
  }
  fmt::print("{}: {} frames, {}x{}, baseline {} m\n", dir.string(), frames, calib.image_size.width,
             calib.image_size.height, calib.baseline);
  fmt::print("disparity (SGBM)   mean abs {:.3f} px, bad > 1 px {:.1f}%, density {:.1f}%\n", mean(d_mae), 100 * mean(d_bad),
             100 * mean(d_density));
  fmt::print("mixed flow ({})    background end-point error mean {:.3f} px, median {:.3f} px\n",
             to_string(config.stereo.flow), mean(epe_mean), median(epe_median));
  fmt::print("odometry           ok {}/{}; |dV|/|V| median {:.2f}% mean {:.2f}% max {:.2f}%\n", ok, steps,
             100 * median(e_t), 100 * mean(e_t), 100 * maximum(e_t));
  fmt::print("                   |dW| median {:.4f} mean {:.4f} max {:.4f} deg/frame; |dW|/|W| median {:.2f}% (n {})\n",
             median(e_r_deg), mean(e_r_deg), maximum(e_r_deg), 100 * median(e_r), e_r.size());
  fmt::print("                   frames ok and within 4 %: {:.1f}%\n",
             steps > 0 ? 100.0 * static_cast<double>(std::count_if(e_t.begin(), e_t.end(), [](double e) { return e < 0.04; })) / steps : 0.0);
  fmt::print("                   ego-flow error median {:.2f}% mean {:.2f}% max {:.2f}%; inlier share {:.2f}\n",
             100 * median(e_flow), 100 * mean(e_flow), 100 * maximum(e_flow), mean(inlier_share));
  fmt::print("evidence           mean on objects {:.3f}, background {:.4f}; lit (> 0) objects {:.1f}%, background {:.2f}%\n",
             mean(ev_obj), mean(ev_bg), 100 * mean(hit_obj), 100 * mean(hit_bg));
  fmt::print("ms per frame       disparity {:.1f}, flow {:.1f}, odometry {:.1f}, residual {:.1f}, segmentation {:.1f}; "
             "total {:.1f} ({:.1f} frames/s)\n",
             ms(times.disparity, frames), ms(times.flow, steps), ms(times.odometry, steps), ms(times.residual, steps),
             ms(times.segmentation, steps), total_ms, total_ms > 0 ? 1000.0 / total_ms : 0.0);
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
  cmd->add_option("--config", o->config_file, "YAML configuration (stereo.* keys)");
  cmd->add_option("--set", o->sets, "Override one configuration key, e.g. --set stereo.flow=farneback (repeatable)");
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
