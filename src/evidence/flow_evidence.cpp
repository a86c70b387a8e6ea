#include "egotrack/evidence/flow_evidence.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include <opencv2/imgproc.hpp>

#include "egotrack/core/error.hpp"
#include "egotrack/core/warp.hpp"
#include "egotrack/evidence/dense_flow.hpp"

namespace egotrack {

struct FlowEvidence::Impl {
  FlowEvidenceConfig config;
  CompensationConfig compensation;
  DenseFlow dense;
  WarpImager imager;
  MotionEvidence evidence;
  cv::Mat source_mask, erode_kernel, fb_error, texture, scratch, reliable, raw8;
  double noise = 0.0;

  Impl(const FlowEvidenceConfig& c, const CompensationConfig& comp)
      : config((validate(c), c)), compensation((validate(comp), comp)), dense(config.preset, config.finest_scale) {
    if (compensation.margin > 0) {
      const int side = 2 * compensation.margin + 1;
      erode_kernel = cv::getStructuringElement(cv::MORPH_RECT, {side, side});
    }
    evidence.model = "flow";
  }

  const MotionEvidence& compute(const Frame& prev, const Frame& cur, const EgoMotion& ego) {
    if (prev.empty() || cur.empty()) throw InputError("flow evidence: empty frame");
    if (prev.size() != cur.size()) {
      throw InputError("flow evidence: frame " + std::to_string(cur.index) + " (" + cur.source +
                       ") differs in size from the previous frame");
    }
    auto& ev = evidence;
    ev.frame = cur.index;
    ev.trusted = ego.ok;
    const Warp warp = ego.ok ? ego.warp : Warp::identity(ego.warp.model);
    imager.warp(prev.gray, warp, ev.warped_prev, &source_mask);
    ev.current = cur.gray;
    if (compensation.margin > 0) {
      cv::erode(source_mask, ev.valid, erode_kernel, {-1, -1}, 1, cv::BORDER_CONSTANT, cv::Scalar(0));
    } else {
      source_mask.copyTo(ev.valid);
    }
    // Flow from the current frame to the warped previous one, so that the evidence sits where
    // the object is now, not where it was.
    const cv::Mat& f = dense.compute(cur.gray, ev.warped_prev, config.check_consistency);
    if (config.check_consistency) forward_backward_error(f, dense.backward(), fb_error);
    const bool textured = config.min_texture > 0.0;
    if (textured) patch_texture(cur.gray, config.texture_window, texture, scratch);

    // Reliable: inside R, consistent both ways, textured.
    reliable.create(cur.size(), CV_8U);
    const auto tol = static_cast<float>(config.consistency), rel = static_cast<float>(config.consistency_relative);
    const auto min_tex = static_cast<float>(config.min_texture);
    for (int y = 0; y < cur.gray.rows; ++y) {
      const auto* fp = f.ptr<cv::Vec2f>(y);
      const uchar* v = ev.valid.ptr<uchar>(y);
      const float* e = config.check_consistency ? fb_error.ptr<float>(y) : nullptr;
      const float* t = textured ? texture.ptr<float>(y) : nullptr;
      uchar* r = reliable.ptr<uchar>(y);
      for (int x = 0; x < cur.gray.cols; ++x) {
        bool ok = v[x] != 0;
        if (ok && e) ok = e[x] <= tol + rel * std::sqrt(fp[x][0] * fp[x][0] + fp[x][1] * fp[x][1]);
        if (ok && t) ok = t[x] >= min_tex;
        r[x] = ok ? 255 : 0;
      }
    }
    noise = std::max(config.min_noise, flow_magnitude_quantile(f, reliable, config.noise_quantile));
    const auto gate = static_cast<float>(config.noise_factor * noise), scale = static_cast<float>(config.scale);
    ev.diff.create(cur.size(), CV_32F);
    for (int y = 0; y < cur.gray.rows; ++y) {
      const auto* fp = f.ptr<cv::Vec2f>(y);
      const uchar* r = reliable.ptr<uchar>(y);
      float* d = ev.diff.ptr<float>(y);
      for (int x = 0; x < cur.gray.cols; ++x) {
        const float excess = std::sqrt(fp[x][0] * fp[x][0] + fp[x][1] * fp[x][1]) - gate;
        d[x] = r[x] != 0 && excess > 0.0f ? excess / (excess + scale) : 0.0f;
      }
    }
    cv::integral(ev.diff, ev.integral, CV_64F);
    if (compensation.keep_raw_diff) {
      cv::absdiff(cur.gray, prev.gray, raw8);
      raw8.convertTo(ev.raw_diff, CV_32F, 1.0 / 255.0);
    }
    return ev;
  }
};

FlowEvidence::FlowEvidence(const FlowEvidenceConfig& config, const CompensationConfig& compensation)
    : impl_(std::make_unique<Impl>(config, compensation)) {}
FlowEvidence::~FlowEvidence() = default;
FlowEvidence::FlowEvidence(FlowEvidence&&) noexcept = default;
FlowEvidence& FlowEvidence::operator=(FlowEvidence&&) noexcept = default;

const MotionEvidence& FlowEvidence::compute(const Frame& prev, const Frame& cur, const EgoMotion& ego) {
  return impl_->compute(prev, cur, ego);
}
const cv::Mat& FlowEvidence::flow() const { return impl_->dense.forward(); }
double FlowEvidence::noise() const { return impl_->noise; }

}  // namespace egotrack
