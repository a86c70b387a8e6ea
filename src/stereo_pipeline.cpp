#include "egotrack/stereo_pipeline.hpp"

#include <chrono>

#include <fmt/format.h>

#include "egotrack/error.hpp"
#include "egotrack/residual_flow.hpp"

namespace egotrack {
namespace {

using Clock = std::chrono::steady_clock;

double ms_since(Clock::time_point start) {
  return std::chrono::duration<double, std::milli>(Clock::now() - start).count();
}

std::string size_text(cv::Size s) { return fmt::format("{}x{}", s.width, s.height); }

}  // namespace

struct StereoPipeline::Impl {
  StereoConfig config;
  StereoCalib calib;
  DisparityEstimator disparity;
  MixedFlow flow;
  StereoOdometry odometry;
  ResidualFlow residual;
  cv::Mat prev_gray;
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
    auto& r = result;
    r.frame = left.index;
    r.times = {};
    r.boxes.clear();

    auto t0 = Clock::now();
    r.disparity = disparity.compute(left.gray, right.gray);
    r.times.disparity = ms_since(t0);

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
    r.flow = flow.compute(left.gray, prev_gray);
    r.times.flow = ms_since(t0);

    t0 = Clock::now();
    r.motion = odometry.estimate(left.gray, r.disparity, r.flow);
    r.times.odometry = ms_since(t0);

    t0 = Clock::now();
    const MotionEvidence& ev = residual.compute(left.index, r.motion, r.disparity, r.flow);
    r.evidence = &ev;
    r.residual = residual.residual();
    r.ego = ego_motion_from_flow(r.motion, residual.ego_flow(), ev.valid);
    r.times.residual = ms_since(t0);

    t0 = Clock::now();
    if (r.motion.ok) r.boxes = segment_residual(r.residual, ev.valid, config);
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
void StereoPipeline::reset() {
  impl_->prev_gray.release();
  impl_->size = cv::Size();
}

}  // namespace egotrack
