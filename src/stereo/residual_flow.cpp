#include "egotrack/stereo/residual_flow.hpp"

#include <algorithm>
#include <array>
#include <cmath>

#include <fmt/format.h>
#include <opencv2/imgproc.hpp>
#include <opencv2/video/tracking.hpp>

#include "egotrack/core/error.hpp"
#include "egotrack/core/parallel.hpp"
#include "egotrack/core/warp.hpp"

namespace egotrack {

// ---------------------------------------------------------------------------------------------
// Mixed flow.

struct MixedFlow::Impl {
  StereoConfig config;
  cv::Ptr<cv::DISOpticalFlow> dis;
  cv::Mat flow;

  explicit Impl(const StereoConfig& c) : config((validate(c), c)) {
    switch (config.flow) {
      case FlowMethod::DisUltrafast: dis = cv::DISOpticalFlow::create(cv::DISOpticalFlow::PRESET_ULTRAFAST); break;
      case FlowMethod::DisFast: dis = cv::DISOpticalFlow::create(cv::DISOpticalFlow::PRESET_FAST); break;
      case FlowMethod::DisMedium: dis = cv::DISOpticalFlow::create(cv::DISOpticalFlow::PRESET_MEDIUM); break;
      case FlowMethod::Farneback: break;
    }
  }

  const cv::Mat& compute(const cv::Mat& cur, const cv::Mat& prev) {
    if (cur.type() != CV_8UC1 || prev.type() != CV_8UC1 || cur.size() != prev.size()) {
      throw InputError("mixed flow: frames must be 8-bit grey images of one size");
    }
    flow.create(cur.size(), CV_32FC2);
    // DIS takes a flow buffer of the right size and type as its initial flow: start from 0,
    // not from last frame's field or uninitialised memory.
    flow.setTo(cv::Scalar::all(0));
    if (dis) {
      dis->calc(cur, prev, flow);
    } else {
      // OpenCV's documented example parameters (pyramid 0.5, 3 levels, window 15).
      cv::calcOpticalFlowFarneback(cur, prev, flow, 0.5, 3, 15, 3, 5, 1.2, 0);
    }
    return flow;
  }
};

MixedFlow::MixedFlow(const StereoConfig& config) : impl_(std::make_unique<Impl>(config)) {}
MixedFlow::~MixedFlow() = default;
MixedFlow::MixedFlow(MixedFlow&&) noexcept = default;
MixedFlow& MixedFlow::operator=(MixedFlow&&) noexcept = default;
const cv::Mat& MixedFlow::compute(const cv::Mat& cur, const cv::Mat& prev) { return impl_->compute(cur, prev); }

// ---------------------------------------------------------------------------------------------
// Ego flow.

void predict_ego_flow(const StereoMotion& motion, const StereoCalib& calib, const cv::Mat& disparity, cv::Mat& ego_flow,
                      cv::Mat& valid) {
  if (disparity.type() != CV_32F) throw InputError("predict_ego_flow: disparity must be CV_32F");
  ego_flow.create(disparity.size(), CV_32FC2);
  valid.create(disparity.size(), CV_8U);
  const cv::Matx33d& K = calib.K;
  const double fx = K(0, 0), fy = K(1, 1), cx = K(0, 2), cy = K(1, 2);
  const double fb = fx * calib.baseline;
  const cv::Matx33d& R = motion.R_prev_cur;
  const cv::Vec3d& t = motion.t_prev_cur;
  parallel::for_rows(cv::Range(0, disparity.rows), [&](const cv::Range& rows) {
    for (int y = rows.start; y < rows.end; ++y) {
      const float* d = disparity.ptr<float>(y);
      cv::Vec2f* e = ego_flow.ptr<cv::Vec2f>(y);
      uchar* v = valid.ptr<uchar>(y);
      const double ny = (y - cy) / fy;
      for (int x = 0; x < disparity.cols; ++x) {
        if (!(d[x] > 0)) {
          e[x] = cv::Vec2f(0, 0), v[x] = 0;
          continue;
        }
        const double Z = fb / d[x];
        const double X = (x - cx) / fx * Z, Y = ny * Z;
        const double px = R(0, 0) * X + R(0, 1) * Y + R(0, 2) * Z + t[0];
        const double py = R(1, 0) * X + R(1, 1) * Y + R(1, 2) * Z + t[1];
        const double pz = R(2, 0) * X + R(2, 1) * Y + R(2, 2) * Z + t[2];
        if (pz <= 1e-6) {
          e[x] = cv::Vec2f(0, 0), v[x] = 0;
          continue;
        }
        e[x] = cv::Vec2f(static_cast<float>(fx * px / pz + cx - x), static_cast<float>(fy * py / pz + cy - y));
        v[x] = 255;
      }
    }
  });
}

// ---------------------------------------------------------------------------------------------
// Residual flow -> MotionEvidence.

struct ResidualFlow::Impl {
  StereoConfig config;
  StereoCalib calib;
  cv::Mat ego, ego_valid, residual, measured, map, warped;
  cv::Mat sobel_x, grad, textured;  // texture mask (empty: not set)
  cv::Mat cur_gray, photo;          // the frame set_texture saw; |cur - warped| (compensated only)
  cv::Mat disparity;                // the current pair's (a header), handed on with the evidence
  EgoMotion ego_2d;
  MotionEvidence evidence;

  Impl(const StereoConfig& c, const StereoCalib& k) : config((validate(c), c)), calib(k) { evidence.model = "residual-flow"; }

  void set_texture(const cv::Mat& gray) {
    if (gray.type() != CV_8UC1) throw InputError("residual flow: the texture frame must be 8-bit grey");
    cur_gray = gray;  // a header: the caller's frame outlives the call that uses it
    if (!(config.min_texture > 0)) {
      textured.release();
      return;
    }
    // Only the gradient along x counts: the disparity is found along the rows, so a horizontal
    // edge gives the matcher nothing (measured on the 3-D scenes: ground edges lit up).
    cv::Sobel(gray, sobel_x, CV_16S, 1, 0, 3);
    cv::convertScaleAbs(sobel_x, sobel_x);
    sobel_x.convertTo(grad, CV_16U);
    cv::blur(grad, grad, cv::Size(5, 5));
    // Sobel's 3x3 kernel weighs a unit step 4x: compare in grey levels per pixel.
    cv::compare(grad, 4.0 * config.min_texture, textured, cv::CMP_GE);
  }

  const MotionEvidence& compute(int frame, const StereoMotion& motion, const cv::Mat& disparity, const cv::Mat& mixed) {
    if (mixed.type() != CV_32FC2 || disparity.type() != CV_32F || mixed.size() != disparity.size()) {
      throw InputError("residual flow: expected a CV_32FC2 flow and a CV_32F disparity of one size");
    }
    predict_ego_flow(motion, calib, disparity, ego, ego_valid);
    this->disparity = disparity;
    return evidence_of(frame, motion, mixed, false);
  }

  const cv::Mat& warp_previous(const StereoMotion& motion, const cv::Mat& disparity, const cv::Mat& prev) {
    if (prev.type() != CV_8UC1 || disparity.type() != CV_32F || prev.size() != disparity.size()) {
      throw InputError("residual flow: expected an 8-bit grey frame and a CV_32F disparity of one size");
    }
    predict_ego_flow(motion, calib, disparity, ego, ego_valid);
    this->disparity = disparity;
    ego_2d = ego_motion_from_flow(motion, ego, ego_valid);
    const EgoMotion& fallback = ego_2d;
    // Pixels without depth take the flow of the fitted homography, so the dense flow sees a
    // coherent image there (they stay invalid in the evidence).
    const cv::Matx33d H_prev_cur = fallback.ok ? fallback.warp.H_cur_prev.inv() : cv::Matx33d::eye();
    map.create(prev.size(), CV_32FC2);
    parallel::for_rows(cv::Range(0, prev.rows), [&](const cv::Range& rows) {
      for (int y = rows.start; y < rows.end; ++y) {
        cv::Vec2f* e = ego.ptr<cv::Vec2f>(y);
        const uchar* v = ego_valid.ptr<uchar>(y);
        cv::Vec2f* m = map.ptr<cv::Vec2f>(y);
        for (int x = 0; x < prev.cols; ++x) {
          if (!v[x]) {
            const cv::Vec3d p = H_prev_cur * cv::Vec3d(x, y, 1.0);
            e[x] = std::abs(p[2]) > 1e-12 ? cv::Vec2f(static_cast<float>(p[0] / p[2] - x), static_cast<float>(p[1] / p[2] - y))
                                          : cv::Vec2f(0, 0);
          }
          m[x] = cv::Vec2f(static_cast<float>(x) + e[x][0], static_cast<float>(y) + e[x][1]);
        }
      }
    });
    cv::remap(prev, warped, map, cv::noArray(), cv::INTER_LINEAR, cv::BORDER_REPLICATE);
    return warped;
  }

  const MotionEvidence& compute_compensated(int frame, const StereoMotion& motion, const cv::Mat& residual_flow) {
    if (residual_flow.type() != CV_32FC2 || residual_flow.size() != ego.size()) {
      throw InputError("residual flow: the compensated flow must be CV_32FC2 of the warped frame's size");
    }
    photo.release();
    if (config.photometric_gate > 0 && cur_gray.size() == warped.size()) {
      cv::absdiff(cur_gray, warped, photo);
      cv::dilate(photo, photo, cv::Mat());  // 3x3: an object's own edge pixels keep their evidence
    }
    return evidence_of(frame, motion, residual_flow, true);
  }

  /// `flow` is the mixed flow (compensated = false) or the flow against the ego-warped previous
  /// frame, i.e. the residual itself (compensated = true).
  const MotionEvidence& evidence_of(int frame, const StereoMotion& motion, const cv::Mat& flow, bool compensated) {
    const cv::Mat& mixed = flow;
    const cv::Size size = mixed.size();
    const bool use_texture = !textured.empty() && textured.size() == size;
    const bool use_photo = compensated && !photo.empty() && photo.size() == size;
    const double gate = config.photometric_gate;
    residual.create(size, CV_32F);
    measured.create(size, CV_8U);
    evidence.frame = frame;
    evidence.trusted = motion.ok;
    evidence.diff.create(size, CV_32F);
    evidence.valid.create(size, CV_8U);
    evidence.raw_diff.create(size, CV_32F);
    evidence.warped_prev.release();
    evidence.disparity = disparity.size() == size ? disparity : cv::Mat();

    const double fx = calib.K(0, 0), fy = calib.K(1, 1), cx = calib.K(0, 2), cy = calib.K(1, 2);
    const double fb = fx * calib.baseline;
    const cv::Vec3d& t = motion.t_prev_cur;
    const double fs2 = config.flow_sigma * config.flow_sigma, ds2 = config.disparity_sigma * config.disparity_sigma;
    const double floor = config.residual_floor, inv_scale = 1.0 / config.residual_scale;
    const int m = config.margin;
    const double xmax = size.width - 1 - m, ymax = size.height - 1 - m;
    // The uncompensated panel shows the mixed flow's magnitude, 16 px = 1.
    constexpr double kRawScale = 1.0 / 16.0;
    parallel::for_rows(cv::Range(0, size.height), [&](const cv::Range& rows) {
      for (int y = rows.start; y < rows.end; ++y) {
        const cv::Vec2f* mf = mixed.ptr<cv::Vec2f>(y);
        const cv::Vec2f* ef = ego.ptr<cv::Vec2f>(y);
        const uchar* ev = ego_valid.ptr<uchar>(y);
        const uchar* tx = use_texture ? textured.ptr<uchar>(y) : nullptr;
        float* r = residual.ptr<float>(y);
        float* out = evidence.diff.ptr<float>(y);
        float* raw = evidence.raw_diff.ptr<float>(y);
        uchar* valid = evidence.valid.ptr<uchar>(y);
        uchar* meas = measured.ptr<uchar>(y);
        const uchar* ph = use_photo ? photo.ptr<uchar>(y) : nullptr;
        const bool row_in = y >= m && y <= ymax;
        for (int x = 0; x < size.width; ++x) {
          // Residual (rx, ry) and mixed flow (mx, my), whichever was measured.
          const double rx = compensated ? mf[x][0] : mf[x][0] - ef[x][0];
          const double ry = compensated ? mf[x][1] : mf[x][1] - ef[x][1];
          const double mx = rx + ef[x][0], my = ry + ef[x][1];
          raw[x] = static_cast<float>(std::min(1.0, std::sqrt(mx * mx + my * my) * kRawScale));
          const double px = x + mx, py = y + my;
          // Seen: the pixel came from inside the previous frame (MotionEvidence::valid).
          // Measured: besides, it has a depth and texture along x, so the residual means
          // something. A pixel seen but not measured has evidence 0 and stays valid: the
          // clusterer continues an object's box to the frame edge only across pixels the
          // previous frame did not see, and a walker's untextured ground is not one of them
          // (measured on the street scenes: every walker's box ran down to the frame bottom).
          const bool seen = row_in && x >= m && x <= xmax && px >= m && py >= m && px <= xmax && py <= ymax;
          valid[x] = seen ? 255 : 0;
          if (!(seen && ev[x] && (!tx || tx[x]))) {
            r[x] = 0.0f, out[x] = 0.0f, meas[x] = 0;
            continue;
          }
          meas[x] = 255;
          double s = std::sqrt(rx * rx + ry * ry);  // per pixel: std::hypot's overflow care costs
          if (config.residual_normalize) {
            // d(ego flow)/d(disparity): the translation term (f t - x' tz) / Z with 1/Z = d / (f B).
            const double xc = x - cx, yc = y - cy;
            const double gx = (fx * t[0] - xc * t[2]) / fb, gy = (fy * t[1] - yc * t[2]) / fb;
            s /= std::sqrt(fs2 + (gx * gx + gy * gy) * ds2);
          }
          r[x] = static_cast<float>(s);
          out[x] = ph && ph[x] < gate ? 0.0f : static_cast<float>(std::clamp((s - floor) * inv_scale, 0.0, 1.0));
        }
      }
    });
    cv::integral(evidence.diff, evidence.integral, CV_64F);
    return evidence;
  }
};

ResidualFlow::ResidualFlow(const StereoConfig& config, const StereoCalib& calib)
    : impl_(std::make_unique<Impl>(config, calib)) {}
ResidualFlow::~ResidualFlow() = default;
ResidualFlow::ResidualFlow(ResidualFlow&&) noexcept = default;
ResidualFlow& ResidualFlow::operator=(ResidualFlow&&) noexcept = default;
const MotionEvidence& ResidualFlow::compute(int frame, const StereoMotion& motion, const cv::Mat& disparity,
                                            const cv::Mat& mixed_flow) {
  return impl_->compute(frame, motion, disparity, mixed_flow);
}
const cv::Mat& ResidualFlow::warp_previous(const StereoMotion& motion, const cv::Mat& disparity, const cv::Mat& prev_gray) {
  return impl_->warp_previous(motion, disparity, prev_gray);
}
const EgoMotion& ResidualFlow::ego_motion() const { return impl_->ego_2d; }
const MotionEvidence& ResidualFlow::compute_compensated(int frame, const StereoMotion& motion,
                                                        const cv::Mat& residual_flow) {
  return impl_->compute_compensated(frame, motion, residual_flow);
}
void ResidualFlow::set_texture(const cv::Mat& cur_gray) { impl_->set_texture(cur_gray); }
const cv::Mat& ResidualFlow::residual() const { return impl_->residual; }
const cv::Mat& ResidualFlow::measured() const { return impl_->measured; }
const cv::Mat& ResidualFlow::ego_valid() const { return impl_->ego_valid; }
const cv::Mat& ResidualFlow::ego_flow() const { return impl_->ego; }

// ---------------------------------------------------------------------------------------------
// Min & Huang's segmentation of the residual flow.

std::vector<cv::Rect2d> segment_residual(const cv::Mat& residual, const cv::Mat& valid, const StereoConfig& config) {
  if (residual.type() != CV_32F || valid.type() != CV_8U || residual.size() != valid.size()) {
    throw InputError("segment_residual: expected a CV_32F residual and a CV_8U valid mask of one size");
  }
  // Otsu (Eq. 15) on a 256-bin histogram of the residual inside the valid region, over
  // [0, max]: the threshold maximising the between-class variance.
  double max_r = 0.0;
  cv::minMaxLoc(residual, nullptr, &max_r, nullptr, nullptr, valid);
  std::vector<cv::Rect2d> boxes;
  if (!(max_r > config.seg_min_threshold)) return boxes;
  constexpr int kBins = 256;
  std::array<double, kBins> hist{};
  const double bin = max_r / kBins;
  double total = 0.0, sum_all = 0.0;
  for (int y = 0; y < residual.rows; ++y) {
    const float* r = residual.ptr<float>(y);
    const uchar* v = valid.ptr<uchar>(y);
    for (int x = 0; x < residual.cols; ++x) {
      if (!v[x]) continue;
      const int b = std::min(kBins - 1, static_cast<int>(r[x] / bin));
      hist[static_cast<std::size_t>(b)] += 1.0;
    }
  }
  for (int b = 0; b < kBins; ++b) total += hist[static_cast<std::size_t>(b)], sum_all += b * hist[static_cast<std::size_t>(b)];
  double w0 = 0.0, sum0 = 0.0, best = -1.0;
  int best_bin = 0;
  for (int b = 0; b < kBins - 1; ++b) {
    w0 += hist[static_cast<std::size_t>(b)];
    sum0 += b * hist[static_cast<std::size_t>(b)];
    const double w1 = total - w0;
    if (w0 <= 0 || w1 <= 0) continue;
    const double m0 = sum0 / w0, m1 = (sum_all - sum0) / w1;
    const double between = w0 * w1 * (m0 - m1) * (m0 - m1);
    if (between > best) best = between, best_bin = b;
  }
  const double threshold = std::max(config.seg_min_threshold, (best_bin + 1) * bin);

  cv::Mat fg = residual > threshold;
  fg &= valid;
  if (config.seg_close > 0) {
    const cv::Mat kernel = cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(config.seg_close, config.seg_close));
    cv::morphologyEx(fg, fg, cv::MORPH_CLOSE, kernel);
  }
  cv::Mat labels, stats, centroids;
  const int n = cv::connectedComponentsWithStats(fg, labels, stats, centroids, 8, CV_32S);
  const double max_area = config.seg_max_box_area * residual.rows * residual.cols;
  for (int i = 1; i < n; ++i) {
    const int* s = stats.ptr<int>(i);
    if (s[cv::CC_STAT_AREA] < config.seg_min_area) continue;
    const cv::Rect2d box(s[cv::CC_STAT_LEFT], s[cv::CC_STAT_TOP], s[cv::CC_STAT_WIDTH], s[cv::CC_STAT_HEIGHT]);
    if (box.area() > max_area || box.width < config.seg_min_side || box.height < config.seg_min_side) continue;
    boxes.push_back(box);
  }
  return boxes;
}

// ---------------------------------------------------------------------------------------------
// The 2-D warp of the ego flow, for the particle filter and the track manager.

EgoMotion ego_motion_from_flow(const StereoMotion& motion, const cv::Mat& ego_flow, const cv::Mat& valid, int step) {
  EgoMotion ego;
  ego.estimator = "stereo";
  ego.warp = Warp::identity(WarpModelKind::Homography);
  ego.features = motion.corners;
  ego.matches = motion.points;
  ego.inliers = motion.inliers;
  ego.rms = motion.rms;
  if (!motion.ok) {
    ego.message = motion.message.empty() ? "stereo odometry failed" : motion.message;
    return ego;
  }
  std::vector<cv::Point2f> prev, cur;
  step = std::max(1, step);
  for (int y = step / 2; y < ego_flow.rows; y += step) {
    const cv::Vec2f* e = ego_flow.ptr<cv::Vec2f>(y);
    const uchar* v = valid.ptr<uchar>(y);
    for (int x = step / 2; x < ego_flow.cols; x += step) {
      if (!v[x]) continue;
      cur.emplace_back(static_cast<float>(x), static_cast<float>(y));
      prev.emplace_back(static_cast<float>(x) + e[x][0], static_cast<float>(y) + e[x][1]);
    }
  }
  if (prev.size() < 8) {
    ego.message = fmt::format("{} grid points with depth, need 8", prev.size());
    return ego;
  }
  const auto warp = fit_warp(WarpModelKind::Homography, prev, cur);
  if (!warp) {
    ego.message = "degenerate ego flow (no homography)";
    return ego;
  }
  ego.warp = *warp;
  ego.ok = true;
  ego.confidence = motion.points > 0 ? static_cast<double>(motion.inliers) / motion.points : 0.0;
  return ego;
}

}  // namespace egotrack
