#pragma once
/// @file tracker.hpp
/// The facade: one of each stage, run per frame. Every stage is usable on its own too.

#include <memory>
#include <vector>

#include "egotrack/config.hpp"
#include "egotrack/registration/estimator.hpp"
#include "egotrack/core/types.hpp"

namespace egotrack {

/// Wall time of each stage for one frame, milliseconds.
struct StageTimes {
  double ego = 0, compensation = 0, filter = 0, clusters = 0, tracks = 0;
  [[nodiscard]] double total() const { return ego + compensation + filter + clusters + tracks; }
};

/// What one call of Tracker::process produced.
struct TrackerResult {
  int frame = 0;                        ///< Frame::index of the processed frame.
  bool first = true;                    ///< The first frame: no ego-motion, no evidence yet.
  EgoMotion ego;                        ///< Previous processed frame -> this one.
  const MotionEvidence* evidence = nullptr;  ///< Owned by the Tracker; valid until the next call.
  std::vector<Particle> particles;
  std::vector<Cluster> clusters;
  std::vector<Track> tracks;            ///< Live tracks (tentative and confirmed) and those ended now.
  StageTimes times;

  /// The confirmed tracks of this frame.
  [[nodiscard]] std::vector<Track> confirmed() const;
};

/// Runs ego-motion estimation, compensation, the adaptive particle filter, clustering and
/// track management on each frame in turn.
///
/// Preconditions: frames come in order and keep one size. The result for a fixed seed does
/// not depend on the number of threads.
class Tracker {
 public:
  /// Validates the config (ConfigError naming the key) and builds the stages.
  explicit Tracker(const TrackerConfig& config = {});
  /// As above, but with an estimator built by the caller (e.g. the epipolar estimator with an
  /// IMU log and intrinsics, which the config cannot carry). Precondition: `estimator` is not
  /// null; `config.ego` is then ignored.
  Tracker(const TrackerConfig& config, std::unique_ptr<EgoMotionEstimator> estimator);
  ~Tracker();
  Tracker(Tracker&&) noexcept;
  Tracker& operator=(Tracker&&) noexcept;

  /// Processes the next frame. Throws InputError when its size differs from the first frame's.
  const TrackerResult& process(const Frame& frame);

  /// Runs the particle filter, clustering and track management on evidence made by the caller
  /// (e.g. the stereo residual flow, stereo/pipeline.hpp), skipping the tracker's own
  /// estimator and compensation. `ego_cur_prev` (maps the previous frame to `frame`) carries
  /// particles and tracks along; the result's `evidence` points to `evidence`, so it must
  /// outlive the use of the result. Every call is a filter step (result.first is false).
  /// Throws InputError when the evidence's size differs from the frame's.
  const TrackerResult& process(const Frame& frame, const EgoMotion& ego_cur_prev, const MotionEvidence& evidence);

  /// Forgets all state; the next frame is treated as the first.
  void reset();

  [[nodiscard]] const TrackerConfig& config() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace egotrack
