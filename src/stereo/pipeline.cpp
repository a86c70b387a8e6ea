#include "egotrack/stereo/pipeline.hpp"

#include <fmt/format.h>

#include "egotrack/core/error.hpp"
#include "egotrack/core/timing.hpp"
#include "egotrack/stereo/disparity.hpp"
#include "egotrack/stereo/residual_flow.hpp"
#include "core/format.hpp"

namespace egotrack {

struct StereoPipeline::Impl {
  StereoConfig config;
  StereoCalib calib;
  DisparityEstimator disparity;
  MixedFlow flow;
  StereoOdometry odometry;
  ResidualFlow residual;
  cv::Mat prev_gray, mixed, given_disparity;
  cv::Size size;
  StereoResult result;

  Impl(const StereoConfig& c, const StereoCalib& k)
      : config((validate(c), c)), calib(k), disparity(c), flow(c), odometry(c, k), residual(c, k) {}

  const StereoResult& process(const Frame& left, const Frame& right) {
    if (left.empty() || right.empty()) {
      throw InputError(fmt::format("{}: empty stereo frame {}", left.empty() ? left.source : right.source, left.index));
    }
    if (left.size() != right.size()) {
      throw InputError(fmt::format("{}: right frame {} differs from the left frame's {} ({})", right.source,
                                   size_text(right.size()), size_text(left.size()), left.source));
    }
    check_size(left);
    const auto t0 = Clock::now();
    const cv::Mat& d = disparity.compute(left.gray, right.gray);
    return run(left, d, ms_since(t0));
  }

  const StereoResult& process(const Frame& left, const cv::Mat& given) {
    if (left.empty()) throw InputError(fmt::format("{}: empty frame {}", left.source, left.index));
    if (given.type() != CV_32F || given.size() != left.size()) {
      throw InputError(fmt::format("{}: the disparity must be CV_32F of the frame's size {}", left.source,
                                   size_text(left.size())));
    }
    check_size(left);
    given.copyTo(given_disparity);
    return run(left, given_disparity, 0.0);
  }

  void check_size(const Frame& left) {
    if (size.empty()) {
      if (!calib.image_size.empty() && calib.image_size != left.size()) {
        throw InputError(fmt::format("{}: frame size {} differs from the stereo calibration's {}", left.source,
                                     size_text(left.size()), size_text(calib.image_size)));
      }
      size = left.size();
    } else if (left.size() != size) {
      throw InputError(fmt::format("{}: frame size {} differs from the first frame's {}", left.source,
                                   size_text(left.size()), size_text(size)));
    }
  }

  const StereoResult& run(const Frame& left, const cv::Mat& disparity_cur, double disparity_ms) {
    auto& r = result;
    r.frame = left.index;
    r.times = {};
    r.boxes.clear();
    r.disparity = disparity_cur;
    r.times.disparity = disparity_ms;
    auto t0 = Clock::now();

    if (prev_gray.empty()) {
      r.first = true;
      r.flow.release();
      r.motion = StereoMotion{};
      r.ego = EgoMotion{};
      r.evidence = nullptr;
      r.residual.release();
      left.gray.copyTo(prev_gray);
      return r;
    }
    r.first = false;
    t0 = Clock::now();
    residual.set_texture(left.gray);
    const double texture_ms = ms_since(t0);

    if (config.compensated_flow) {
      // Odometry on tracked corners, then the dense flow against the ego-warped previous frame:
      // the background then barely moves and the flow found is the residual itself.
      t0 = Clock::now();
      r.motion = odometry.estimate_tracked(left.gray, r.disparity, prev_gray);
      r.times.odometry = ms_since(t0);

      t0 = Clock::now();
      const cv::Mat& warped = residual.warp_previous(r.motion, r.disparity, prev_gray);
      r.times.residual = ms_since(t0);

      t0 = Clock::now();
      const cv::Mat& residual_flow = flow.compute(left.gray, warped);
      r.times.flow = ms_since(t0);

      t0 = Clock::now();
      const MotionEvidence& ev = residual.compute_compensated(left.index, r.motion, residual_flow);
      cv::add(residual.ego_flow(), residual_flow, mixed);  // the mixed flow, for callers
      r.flow = mixed;
      r.evidence = &ev;
      r.ego = residual.ego_motion();
      r.times.residual += ms_since(t0);
    } else {
      t0 = Clock::now();
      r.flow = flow.compute(left.gray, prev_gray);
      r.times.flow = ms_since(t0);

      t0 = Clock::now();
      r.motion = odometry.estimate(left.gray, r.disparity, r.flow);
      r.times.odometry = ms_since(t0);

      t0 = Clock::now();
      const MotionEvidence& ev = residual.compute(left.index, r.motion, r.disparity, r.flow);
      r.evidence = &ev;
      r.ego = ego_motion_from_flow(r.motion, residual.ego_flow(), residual.ego_valid());
      r.times.residual = ms_since(t0);
    }
    r.residual = residual.residual();
    r.measured = residual.measured();
    r.times.residual += texture_ms;

    t0 = Clock::now();
    if (r.motion.ok) r.boxes = segment_residual(r.residual, r.measured, config);
    r.times.segmentation = ms_since(t0);

    left.gray.copyTo(prev_gray);  // same size every frame: copyTo reuses the buffer
    return r;
  }
};

StereoPipeline::StereoPipeline(const StereoConfig& config, const StereoCalib& calib)
    : impl_(std::make_unique<Impl>(config, calib)) {}
StereoPipeline::~StereoPipeline() = default;
StereoPipeline::StereoPipeline(StereoPipeline&&) noexcept = default;
StereoPipeline& StereoPipeline::operator=(StereoPipeline&&) noexcept = default;
const StereoResult& StereoPipeline::process(const Frame& left, const Frame& right) { return impl_->process(left, right); }
const StereoResult& StereoPipeline::process(const Frame& left, const cv::Mat& disparity) {
  return impl_->process(left, disparity);
}
void StereoPipeline::reset() {
  impl_->prev_gray.release();
  impl_->size = cv::Size();
}

}  // namespace egotrack
