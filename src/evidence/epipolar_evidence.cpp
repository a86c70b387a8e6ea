#include "egotrack/evidence/epipolar_evidence.hpp"

#include <algorithm>
#include <cmath>

#include <opencv2/imgproc.hpp>

#include "egotrack/core/error.hpp"
#include "egotrack/evidence/dense_flow.hpp"

namespace egotrack {
namespace {

/// Distance of p from the segment [a, b].
inline double segment_distance(double px, double py, double ax, double ay, double bx, double by) {
  const double ux = bx - ax, uy = by - ay, l2 = ux * ux + uy * uy;
  double s = l2 > 1e-12 ? ((px - ax) * ux + (py - ay) * uy) / l2 : 0.0;
  s = std::clamp(s, 0.0, 1.0);
  return std::hypot(px - (ax + s * ux), py - (ay + s * uy));
}

/// How a static point's match is predicted for this pair.
enum class Mode { Segment, Line, Warp };

}  // namespace

struct EpipolarEvidence::Impl {
  EpipolarEvidenceConfig config;
  DenseFlow flow;
  MotionEvidence evidence;

  explicit Impl(const EpipolarEvidenceConfig& c) : config((validate(c), c)), flow(config.flow) {}

  const MotionEvidence& compute(const Frame& prev, const Frame& cur, const EgoMotion& ego) {
    if (prev.empty() || cur.empty()) throw InputError("epipolar evidence: empty frame");
    if (prev.size() != cur.size()) {
      throw InputError("epipolar evidence: frame " + std::to_string(cur.index) + " (" + cur.source +
                       ") differs in size from the previous frame");
    }
    const cv::Size size = cur.size();
    auto& ev = evidence;
    ev.frame = cur.index;
    ev.trusted = ego.ok;
    // Flow from cur back to prev gives each pixel of cur (where the evidence lives) its match
    // in prev; the flow from prev to cur checks it.
    flow.compute(cur.gray, prev.gray, true);
    const cv::Mat& flow_back = flow.forward();  // cur -> prev, CV_32FC2
    const cv::Mat& flow_fwd = flow.backward();  // prev -> cur

    const EpipolarGeometry& g = ego.epipolar;
    Mode mode = Mode::Warp;
    if (ego.ok && g.ok && !g.pure_rotation) mode = g.calibrated ? Mode::Segment : Mode::Line;
    ev.model = mode == Mode::Segment ? "epipolar"
               : mode == Mode::Line  ? "epipolar (fundamental matrix: line distance only)"
               : ego.ok              ? "epipolar: rotation-only fallback (2-D warp residual)"
                                     : "epipolar: no ego-motion (flow magnitude, untrusted)";
    const cv::Matx33d H_inf = g.K * g.R_cur_prev * g.K.inv();
    const cv::Vec3d b = g.K * g.t_cur_prev;
    const double t_norm = cv::norm(g.t_cur_prev);
    const double z_min = g.metric ? config.min_depth : config.min_depth_steps * (t_norm > 0 ? t_norm : 1.0);
    const cv::Matx33d& F = g.F_cur_prev;
    const cv::Matx33d H = ego.ok ? ego.warp.H_cur_prev : cv::Matx33d::eye();

    ev.diff.create(size, CV_32F);
    ev.valid.create(size, CV_8U);
    const int m = config.margin;
    const float lo_x = static_cast<float>(m), lo_y = static_cast<float>(m);
    const float hi_x = static_cast<float>(size.width - 1 - m), hi_y = static_cast<float>(size.height - 1 - m);
    const double noise = config.flow_noise, inv_sat = 1.0 / config.saturation, relative = config.relative_noise;
    const float fb2 = static_cast<float>(config.fb_tolerance * config.fb_tolerance);
    for (int y = 0; y < size.height; ++y) {
      const cv::Vec2f* fb = flow_back.ptr<cv::Vec2f>(y);
      float* d = ev.diff.ptr<float>(y);
      uchar* v = ev.valid.ptr<uchar>(y);
      const bool row_in = y >= m && y <= size.height - 1 - m;
      for (int x = 0; x < size.width; ++x) {
        const float px = static_cast<float>(x) + fb[x][0], py = static_cast<float>(y) + fb[x][1];
        if (!row_in || x < m || x > size.width - 1 - m || !(px >= lo_x && px <= hi_x && py >= lo_y && py <= hi_y)) {
          d[x] = 0.0f, v[x] = 0;
          continue;
        }
        v[x] = 255;
        // Forward-backward: prev's pixel (nearest) must flow back to about here.
        const cv::Vec2f ff = flow_fwd.at<cv::Vec2f>(cvRound(py), cvRound(px));
        const float ex = px + ff[0] - static_cast<float>(x), ey = py + ff[1] - static_cast<float>(y);
        if (ex * ex + ey * ey > fb2) {
          d[x] = 0.0f;
          continue;
        }
        double dist = 0.0;
        if (mode == Mode::Segment) {
          const cv::Vec3d a = H_inf * cv::Vec3d(px, py, 1.0);
          if (a[2] <= 1e-9) {
            d[x] = 0.0f;
            continue;
          }
          // The nearest plausible depth; nearer when the camera would pass it within the step.
          const double z = b[2] < 0 ? std::max(z_min, -2.0 * b[2] / a[2]) : z_min;
          const double w = z * a[2] + b[2];
          const double ix = a[0] / a[2], iy = a[1] / a[2];
          const double nx = (z * a[0] + b[0]) / w, ny = (z * a[1] + b[1]) / w;
          dist = segment_distance(x, y, ix, iy, nx, ny) - relative * std::hypot(x - ix, y - iy);
        } else if (mode == Mode::Line) {
          const cv::Vec3d l = F * cv::Vec3d(px, py, 1.0);
          const double n = std::hypot(l[0], l[1]);
          dist = n > 0 ? std::abs(l[0] * x + l[1] * y + l[2]) / n : 0.0;
        } else {
          const cv::Vec3d q = H * cv::Vec3d(px, py, 1.0);
          dist = std::abs(q[2]) > 1e-12 ? std::hypot(q[0] / q[2] - x, q[1] / q[2] - y) : 0.0;
        }
        d[x] = static_cast<float>(std::min(1.0, std::max(0.0, dist - noise) * inv_sat));
      }
    }
    cv::integral(ev.diff, ev.integral, CV_64F);
    return ev;
  }
};

EpipolarEvidence::EpipolarEvidence(const EpipolarEvidenceConfig& config) : impl_(std::make_unique<Impl>(config)) {}
EpipolarEvidence::~EpipolarEvidence() = default;

const MotionEvidence& EpipolarEvidence::compute(const Frame& prev, const Frame& cur, const EgoMotion& ego) {
  return impl_->compute(prev, cur, ego);
}

}  // namespace egotrack
