#include "egotrack/detector.hpp"

#include "core/frame_checks.hpp"
#include "egotrack/core/timing.hpp"

#include "egotrack/core/error.hpp"
#include "egotrack/evidence/evidence_model.hpp"
#include "egotrack/evidence/threshold_detector.hpp"
#include "egotrack/registration/estimator.hpp"

namespace egotrack {
struct Detector::Impl {
  TrackerConfig config;
  std::unique_ptr<EgoMotionEstimator> estimator;
  std::unique_ptr<EvidenceModel> evidence_model;
  ThresholdDetector detector;
  Frame prev;
  DetectorResult result;

  explicit Impl(const TrackerConfig& c)
      : config((validate(c), c)),
        estimator(make_estimator(config.ego)),
        evidence_model(make_evidence_model(config.evidence, config.compensation)),
        detector(config.detection) {}

  const DetectorResult& process(const Frame& frame) {
    check_next_frame(prev, frame, "detector");
    auto& r = result;
    r.frame = frame.index;
    r.times = {};
    r.boxes.clear();
    r.first = prev.empty();
    if (r.first) {
      // Sizes in the scene's pixels follow the frames' width (pixel_scale_width).
      if (config.pixel_scale_width > 0) detector = ThresholdDetector(scaled_to_width(config, frame.size().width).detection);
      r.ego = EgoMotion{};
      r.evidence = nullptr;
      prev = frame;
      return r;
    }
    auto t0 = Clock::now();
    r.ego = estimator->estimate(prev, frame);
    r.times.ego = ms_since(t0);
    t0 = Clock::now();
    const MotionEvidence& evidence = evidence_model->compute(prev, frame, r.ego);
    r.evidence = &evidence;
    r.times.compensation = ms_since(t0);
    t0 = Clock::now();
    for (const cv::Rect2d& b : detector.detect(evidence, frame)) {
      // Confidence: the mean compensated difference inside the box.
      const double confidence = evidence.window_mean(static_cast<int>(b.x), static_cast<int>(b.y),
                                                     static_cast<int>(b.x + b.width), static_cast<int>(b.y + b.height));
      r.boxes.push_back(BoxRecord{frame.index, -1, b, confidence, -1});
    }
    r.times.detection = ms_since(t0);
    prev = frame;
    return r;
  }
};

Detector::Detector(const TrackerConfig& config) : impl_(std::make_unique<Impl>(config)) {}
Detector::~Detector() = default;
Detector::Detector(Detector&&) noexcept = default;
Detector& Detector::operator=(Detector&&) noexcept = default;

const DetectorResult& Detector::process(const Frame& frame) { return impl_->process(frame); }
std::string_view Detector::estimator_name() const { return impl_->estimator->name(); }

}  // namespace egotrack
