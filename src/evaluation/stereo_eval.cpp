#include "egotrack/evaluation/stereo_eval.hpp"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>
#include <opencv2/imgcodecs.hpp>

#include "egotrack/core/error.hpp"
#include "egotrack/io/calibration.hpp"
#include "egotrack/io/ground_truth.hpp"
#include "egotrack/stereo/odometry.hpp"
#include "egotrack/stereo/residual_flow.hpp"

namespace egotrack {
namespace fs = std::filesystem;

namespace {

std::string frame_file(int index) { return fmt::format("frame_{:06d}.png", index); }

}  // namespace

double StereoEvaluation::within_4pct() const {
  if (steps <= 0) return 0.0;
  const auto n = std::count_if(translation_error.begin(), translation_error.end(), [](double e) { return e < 0.04; });
  return static_cast<double>(n) / steps;
}

StereoTimes StereoEvaluation::mean_times() const {
  auto per = [](double total, int n) { return n > 0 ? total / n : 0.0; };
  return {per(times.disparity, frames), per(times.flow, steps), per(times.odometry, steps), per(times.residual, steps),
          per(times.segmentation, steps)};
}

StereoEvaluation evaluate_stereo(const StereoEvalInput& input, const StereoConfig& config,
                                 const StereoFrameCallback& on_frame) {
  const fs::path& dir = input.dir;
  if (!fs::is_directory(dir)) throw InputError(fmt::format("{}: no such folder", dir.string()));
  const fs::path right_dir = input.right.empty() ? dir / "right" : input.right;
  const fs::path calib_path = input.calib.empty() ? dir / "calib.yaml" : input.calib;
  StereoEvaluation out;
  out.calib = read_stereo_calib(calib_path);
  const StereoCalib& calib = out.calib;
  const std::vector<CameraPose> poses = read_camera_gt_csv(dir / "camera_gt.csv");
  auto pose_of = [&](int index) -> const CameraPose& {
    for (const auto& p : poses) {
      if (p.frame == index) return p;
    }
    throw InputError(fmt::format("{}: no pose for frame {}", (dir / "camera_gt.csv").string(), index));
  };

  FrameSequenceOptions frame_options = input.frames;
  frame_options.strict = true;
  FrameSequence left(dir, frame_options);
  if (!fs::exists(right_dir)) throw InputError(fmt::format("{}: no such file or folder (right frames)", right_dir.string()));
  FrameSequence right(right_dir, frame_options);
  if (left.size() != right.size()) {
    throw InputError(fmt::format("{}: {} right frames, but {} has {} left frames", right_dir.string(), right.size(),
                                 dir.string(), left.size()));
  }
  StereoPipeline pipeline(config, calib);

  cv::Mat gt_flow, gt_valid, est_flow, est_valid;
  std::vector<double> errs;
  std::optional<Frame> prev_left;
  while (auto l = left.next()) {
    auto r = right.next();
    if (!r) throw InputError(fmt::format("{}: no right frame for left frame {}", right_dir.string(), l->index));
    const fs::path gt_path = dir / "disparity" / frame_file(l->index);
    const cv::Mat gt_disp = read_disparity_png(gt_path);
    const StereoResult& s = input.gt_disparity ? pipeline.process(*l, gt_disp) : pipeline.process(*l, *r);
    ++out.frames;
    const fs::path mask_path = dir / "masks" / frame_file(l->index);
    cv::Mat mask = cv::imread(mask_path.string(), cv::IMREAD_GRAYSCALE);
    if (mask.empty()) throw InputError(fmt::format("{}: cannot read the mask", mask_path.string()));
    const DisparityError de = disparity_error(s.disparity, gt_disp);
    out.disparity_mae.push_back(de.mean_abs);
    out.disparity_bad1.push_back(de.bad1);
    out.disparity_density.push_back(de.density);
    out.times.disparity += s.times.disparity;
    if (s.first) {
      prev_left = *l;
      continue;
    }
    ++out.steps;
    out.times.flow += s.times.flow;
    out.times.odometry += s.times.odometry;
    out.times.residual += s.times.residual;
    out.times.segmentation += s.times.segmentation;

    StereoFrameScore row;
    row.frame = l->index;
    row.ok = s.motion.ok;
    row.points = s.motion.points;
    row.inliers = s.motion.inliers;
    row.disparity_mae = de.mean_abs;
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
    out.flow_epe_mean.push_back(summarize(errs).mean);
    out.flow_epe_median.push_back(summarize(errs).median);
    row.flow_epe = out.flow_epe_mean.back();

    if (s.motion.ok) {
      ++out.ok;
      const MotionError me = motion_error(s.motion, truth);
      out.translation_error.push_back(me.translation);
      out.rotation_error_deg.push_back(me.rotation_deg);
      if (cv::norm(truth.W) * 180.0 / CV_PI >= 0.1) out.rotation_error.push_back(me.rotation);
      out.inlier_share.push_back(s.motion.points > 0 ? static_cast<double>(s.motion.inliers) / s.motion.points : 0.0);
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
      out.ego_flow_error.push_back(den > 0 ? num / den : 0.0);
      row.scored_motion = true;
      row.motion = s.motion;
      row.truth = truth;
      row.translation_error = me.translation;
      row.rotation_error_deg = me.rotation_deg;
      row.ego_flow_error = out.ego_flow_error.back();
    }
    // Evidence on the objects against the background, where the residual was measured.
    if (s.evidence) {
      double so = 0, sb = 0;
      long long no = 0, nb = 0, ho = 0, hb = 0;
      for (int y = 0; y < mask.rows; ++y) {
        const float* d = s.evidence->diff.ptr<float>(y);
        const uchar* v = s.measured.ptr<uchar>(y);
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
      if (no > 0) {
        out.evidence_objects.push_back(so / static_cast<double>(no));
        out.lit_objects.push_back(static_cast<double>(ho) / static_cast<double>(no));
      }
      if (nb > 0) {
        out.evidence_background.push_back(sb / static_cast<double>(nb));
        out.lit_background.push_back(static_cast<double>(hb) / static_cast<double>(nb));
      }
    }
    if (on_frame) on_frame(*l, s);
    out.per_frame.push_back(row);
    prev_left = *l;
  }
  return out;
}

}  // namespace egotrack
