#include "egotrack/evidence/ghost_suppression.hpp"

#include <opencv2/imgproc.hpp>

#include "egotrack/core/warp.hpp"

namespace egotrack {

struct GhostSuppression::Impl {
  EvidenceConfig evidence_config;
  CompensationConfig compensation_config;
  // The frame before prev (grey only, in prev2_gray: difference evidence reads no colour),
  // prev's warp from it and whether that warp was ok.
  Frame prev2;
  cv::Mat prev2_gray;
  Warp prev_warp;
  bool prev_ok = false;
  std::unique_ptr<EvidenceModel> older_model;  // made at the first stride
  MotionEvidence combined;
  cv::Mat older_invalid;

  // A copy, not prev's header: a source may fill two buffers in turn (egotrack track), so
  // prev's pixels live only until the frame after the next. Only at a stride is it used.
  void remember(const Frame& prev, const EgoMotion& ego, int step) {
    prev_warp = ego.warp;
    prev_ok = ego.ok;
    if (step <= 1) {
      prev2 = Frame{};
      return;
    }
    prev.gray.copyTo(prev2_gray);
    prev2.index = prev.index;
    prev2.timestamp = prev.timestamp;
    prev2.source = prev.source;
    prev2.gray = prev2_gray;
  }

  const MotionEvidence& combine(const MotionEvidence& evidence, const Frame& cur, const EgoMotion& ego) {
    if (!older_model) older_model = make_evidence_model(evidence_config, compensation_config);
    EgoMotion ego2 = ego;
    ego2.warp = compose_warps(ego.warp, prev_warp, cur.size());
    const MotionEvidence& older = older_model->compute(prev2, cur, ego2);
    MotionEvidence& c = combined;
    c.frame = evidence.frame;
    c.trusted = evidence.trusted;
    c.valid = evidence.valid;  // headers only: valid until the next call, as the evidence itself
    c.raw_diff = evidence.raw_diff;
    c.warped_prev = evidence.warped_prev;
    c.current = evidence.current;  // the clusters' motion region reads it
    c.model = evidence.model;
    cv::min(evidence.diff, older.diff, c.diff);
    cv::compare(older.valid, 0, older_invalid, cv::CMP_EQ);
    evidence.diff.copyTo(c.diff, older_invalid);
    cv::integral(c.diff, c.integral, CV_64F);
    return c;
  }
};

GhostSuppression::GhostSuppression(const EvidenceConfig& evidence, const CompensationConfig& compensation)
    : impl_(std::make_unique<Impl>()) {
  impl_->evidence_config = evidence;
  impl_->compensation_config = compensation;
}
GhostSuppression::~GhostSuppression() = default;
GhostSuppression::GhostSuppression(GhostSuppression&&) noexcept = default;
GhostSuppression& GhostSuppression::operator=(GhostSuppression&&) noexcept = default;

const MotionEvidence& GhostSuppression::apply(const MotionEvidence& evidence, const Frame& prev, const Frame& cur,
                                              const EgoMotion& ego_cur_prev) {
  const int step = cur.index - prev.index;
  const MotionEvidence* out = &evidence;
  if (step > 1 && !impl_->prev2.empty() && impl_->prev_ok && ego_cur_prev.ok) {
    out = &impl_->combine(evidence, cur, ego_cur_prev);
  }
  impl_->remember(prev, ego_cur_prev, step);
  return *out;
}

void GhostSuppression::reset() {
  impl_->prev2 = Frame{};
  impl_->prev_ok = false;
}

}  // namespace egotrack
