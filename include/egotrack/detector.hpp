#pragma once
/// @file detector.hpp
/// Thoduka et al.'s detection pipeline, without the particle filter: per frame the
/// ego-motion, the compensated difference and the threshold detector (evidence/
/// threshold_detector.hpp). `egotrack detect` and the report's "fm-threshold" method run it;
/// the Tracker (tracker.hpp) is the same front end with the particle filter behind it.

#include <memory>
#include <string_view>
#include <vector>

#include "egotrack/core/types.hpp"
#include "egotrack/tracker.hpp"

namespace egotrack {

/// Wall time of each stage for one frame, milliseconds.
struct DetectorTimes {
  double ego = 0, compensation = 0, detection = 0;
  [[nodiscard]] double total() const { return ego + compensation + detection; }
};

/// What one call of Detector::process produced.
struct DetectorResult {
  int frame = 0;      ///< Frame::index of the processed frame.
  bool first = true;  ///< The first frame: no ego-motion, no boxes.
  EgoMotion ego;      ///< Previous processed frame -> this one.
  const MotionEvidence* evidence = nullptr;  ///< Owned by the Detector; valid until the next call.
  /// The detections, in the frame's pixels: id -1, confidence the mean compensated difference
  /// inside the box.
  std::vector<BoxRecord> boxes;
  DetectorTimes times;
};

/// Runs config.ego's estimator, config.compensation and config.detection on each frame in turn;
/// config.detection's sizes in pixels follow the first frame's width (scaled_to_width).
///
/// Preconditions: frames come in order and keep one size.
class Detector {
 public:
  /// Validates the config (ConfigError naming the key) and builds the stages.
  explicit Detector(const TrackerConfig& config = {});
  ~Detector();
  Detector(Detector&&) noexcept;
  Detector& operator=(Detector&&) noexcept;

  /// Processes the next frame. Throws InputError when its size differs from the first frame's.
  const DetectorResult& process(const Frame& frame);
  /// The estimator's name ("fourier-mellin", ...).
  [[nodiscard]] std::string_view estimator_name() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace egotrack
