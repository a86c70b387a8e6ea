#pragma once
/// @file tracker.hpp
/// The facade: one of each stage, run per frame. Every stage is usable on its own too.

#include <memory>
#include <optional>
#include <string_view>
#include <vector>

#include <opencv2/core.hpp>

#include "egotrack/core/camera.hpp"
#include "egotrack/core/config_keys.hpp"
#include "egotrack/core/types.hpp"
#include "egotrack/evidence/config.hpp"
#include "egotrack/evidence/evidence_model.hpp"
#include "egotrack/registration/config.hpp"
#include "egotrack/registration/estimator.hpp"
#include "egotrack/stereo/config.hpp"
#include "egotrack/stereo/pipeline.hpp"
#include "egotrack/tracking/config.hpp"

namespace egotrack {

/// Everything the pipeline runs on: each stage's settings, and how the stages are joined.
struct TrackerConfig {
  static constexpr std::string_view key_path = "";
  EstimatorConfig ego;
  EvidenceConfig evidence;
  CompensationConfig compensation;
  ParticleFilterConfig filter;
  ClusterConfig cluster;
  TrackManagerConfig tracks;
  /// Regions of the previous frame's confirmed tracks, so that a large moving object cannot
  /// pull the camera's warp onto itself (EgoMotionEstimator::set_excluded_regions). Off by
  /// default: on DAVIS it helps where the track box is right (car-shadow) and hurts where it
  /// is too big (scooter-black), docs/tracking.md.
  bool exclude_tracked = false;
  double exclude_margin = 0.1;
  /// At a stride (frame numbers that step by more than 1) an object moves farther than its own
  /// size between two processed frames, and the compensated difference shows it twice: where
  /// it is and where it was. With this on (difference evidence only), the evidence is the
  /// minimum of the differences against the previous and the one before (their warps
  /// composed): where it was differs from one of them only (docs/tracking.md, "Big steps").
  bool ghost_suppression = true;
  int threads = 0;  ///< 0 = all cores (TBB's default); results do not depend on it.
  /// The working size: frame sources scale wider input down to this width (io's
  /// FrameSequenceOptions::max_width; outputs stay in the input's pixels); 0 = input size.
  /// 640 measured best on the real clips and generated sequences (docs/tracking.md, "Working
  /// size"): wider, the pixel sizes scaled by more than 2 lost recall; 480 lost detail of
  /// 640x480 scenes. The Tracker does not resize: callers that give it frames directly pass
  /// them at the working size (or accept the scaled settings at their width).
  int working_width = 640;
  /// The frame width at which the settings that are sizes in the scene's pixels hold (keys
  /// marked "Scales with the working width": filter bins, window and noise, cluster cell,
  /// track gate ...). On frames of another width the Tracker multiplies them by width / this
  /// (scaled_to_width), so that one scene gives one answer at 854x480 and at 427x240; 0 = use
  /// them as given at every width.
  int pixel_scale_width = 320;
  DetectionConfig detection;  ///< Thoduka et al.'s threshold detector (the detect path).
  StereoConfig stereo;        ///< Min & Huang's stereo residual flow (the stereo path).
};

template <class Keys>
void describe(Keys& k, TrackerConfig& c) {
  k.section(c.ego, "ego", "Ego-motion estimation: correspondences and the warp fitted to them.");
  k.section(c.evidence, "evidence", "Which measurement model the particle filter weighs its particles by.");
  k.section(c.compensation, "compensation", "Ego-motion-compensated difference image (the difference evidence).");
  k.section(c.filter, "filter", "Adaptive particle filter (Jung & Sukhatme's Eq. 7-9, KLD-sampling after Fox 2003).");
  k.section(c.cluster, "cluster", "Clustering of particles into object boxes.");
  k.section(c.tracks, "tracks", "Track management: association, confirmation, smoothing.");
  k(c.exclude_tracked, "exclude_tracked", "Take no ego-motion features inside the confirmed tracks of the previous frame.");
  k(c.exclude_margin, "exclude_margin", "Grow each excluded track box by this share of its size on every side.", share());
  k(c.ghost_suppression, "ghost_suppression",
    "At a stride (frame numbers step by more than 1), difference evidence: the minimum of the differences against the "
    "previous two processed frames, so where an object was is not evidence.");
  k(c.threads, "threads", "Worker threads; 0 = all cores. Results do not depend on it.", non_negative());
  k(c.working_width, "working_width",
    "Wider input is processed scaled down to this width (outputs in the input's pixels; --resize overrides); 0 = input "
    "size.",
    in(16, 16384).or_zero());
  k(c.pixel_scale_width, "pixel_scale_width",
    "The frame width at which the keys that scale with the working width hold; at other widths they are multiplied "
    "by width / this; 0 = as given at every width.",
    in(16, 16384).or_zero());
  k.section(c.detection, "detection",
            "Thoduka et al.'s threshold detection over the compensated difference: threshold, edge mask, morphology, "
            "blobs.");
  k.section(c.stereo, "stereo",
            "Min & Huang's stereo-motion fusion: SGBM disparity, mixed flow, visual odometry, residual flow "
            "(docs/stereo.md).");
}

/// Throws ConfigError naming the first bad key of any stage.
void validate(const TrackerConfig& c);

/// What the sizes in the scene's pixels are multiplied by on frames `width` pixels wide:
/// width / pixel_scale_width, or 1 when pixel_scale_width is 0 (or width is not positive).
[[nodiscard]] double pixel_scale(const TrackerConfig& config, int width);

/// The configuration as it applies to frames `width` pixels wide: with pixel_scale_width > 0,
/// every key that is a size in the scene's pixels (Bounds::size_power, docs/configuration.md
/// "Scales with the working width") multiplied by (width / pixel_scale_width)^size_power,
/// rounded and kept inside its bounds; otherwise `config` itself. The Tracker applies it at
/// its first frame. Precondition: width > 0.
[[nodiscard]] TrackerConfig scaled_to_width(const TrackerConfig& config, int width);

/// Wall time of each stage for one frame, milliseconds.
struct StageTimes {
  double ego = 0, compensation = 0, filter = 0, clusters = 0, tracks = 0;
  [[nodiscard]] double total() const { return ego + compensation + filter + clusters + tracks; }
};

/// What a camera rig gives besides the frames; every part is optional.
struct Sensors {
  /// The camera's intrinsics K (ego.kind must be epipolar): the epipolar estimator fits the
  /// essential matrix and hands on R, t; with `imu` it starts from the IMU's motion.
  std::optional<cv::Matx33d> intrinsics;
  /// The image size `intrinsics` is for (0x0 = unknown): frames of another size are refused
  /// at the first frame, as K of another size would make every epipolar line wrong.
  cv::Size intrinsics_size;
  /// Per-frame camera motion (io/imu_log.hpp reads it), for the epipolar prior; needs `intrinsics`.
  std::vector<ImuSample> imu;
  /// The IMU's motion comes frame by frame through Tracker::set_motion_prior (a live IMU, as in
  /// the ROS node) instead of as a log; needs `intrinsics` and ego.kind epipolar.
  bool imu_per_frame = false;
  /// A rectified right camera: Min & Huang's stereo residual flow becomes the motion evidence
  /// (Tracker::process(left, right)).
  std::optional<StereoCalib> stereo;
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
  /// Boxes of earlier frames of the tracks confirmed in this frame, from when they were
  /// tentative (tracks.backfill > 0; TrackManager::backfilled), for outputs written offline.
  std::vector<BoxRecord> backfill;
  StageTimes times;                     ///< The stereo path's own stages are in `stereo->times`.
  /// The stereo path's frame (disparity, odometry, Min & Huang's own boxes); null on the mono
  /// path. Owned by the Tracker; valid until the next call.
  const StereoResult* stereo = nullptr;

  /// The confirmed tracks of this frame.
  [[nodiscard]] std::vector<Track> confirmed() const;
};

/// Runs ego-motion estimation, the motion evidence, the adaptive particle filter, clustering
/// and track management on each frame in turn. Which estimator and which evidence follow from
/// the configuration and the sensors: the mono path (the compensated frame difference), or
/// with a stereo calibration Min & Huang's stereo residual flow.
///
/// Preconditions: frames come in order and keep one size. The result for a fixed seed does
/// not depend on the number of threads.
class Tracker {
 public:
  /// Validates the config (ConfigError naming the key) and the sensors (ConfigError: an IMU
  /// log without intrinsics, or IMU / intrinsics with an estimator other than epipolar), and
  /// builds the stages.
  explicit Tracker(const TrackerConfig& config = {}, const Sensors& sensors = {});
  /// As above, but with an estimator built by the caller. Precondition: `estimator` is not
  /// null; `config.ego` is then ignored.
  Tracker(const TrackerConfig& config, std::unique_ptr<EgoMotionEstimator> estimator);
  ~Tracker();
  Tracker(Tracker&&) noexcept;
  Tracker& operator=(Tracker&&) noexcept;

  /// Processes the next frame (the mono path). Throws InputError when its size differs from
  /// the first frame's, ConfigError when the Tracker was built for stereo.
  const TrackerResult& process(const Frame& frame);

  /// Processes the next rectified stereo pair (the stereo path: Sensors::stereo given).
  /// Throws ConfigError without a stereo calibration, InputError when the sizes differ.
  const TrackerResult& process(const Frame& left, const Frame& right);

  /// Runs the particle filter, clustering and track management on evidence made by the caller,
  /// skipping the tracker's own estimator and evidence. `ego_cur_prev` (maps the previous
  /// frame to `frame`) carries particles and tracks along; the result's `evidence` points to
  /// `evidence`, so it must outlive the use of the result. Every call is a filter step
  /// (result.first is false). Throws InputError when the evidence's size differs from the
  /// frame's.
  const TrackerResult& process(const Frame& frame, const EgoMotion& ego_cur_prev, const MotionEvidence& evidence);

  /// The camera's motion from the previous processed frame to the next one given to
  /// process(frame), as a live IMU measured it (Sensors::imu_per_frame); it holds for that one
  /// call. Without it (or with nullopt) the epipolar estimator starts from RANSAC for that pair.
  /// Ignored unless the Tracker was built with Sensors::imu_per_frame.
  void set_motion_prior(const std::optional<MotionPrior>& prior);

  /// Forgets all state; the next frame is treated as the first.
  void reset();

  /// The configuration as given to the constructor.
  [[nodiscard]] const TrackerConfig& config() const;
  /// The configuration the stages run with: config() scaled to the first frame's width
  /// (scaled_to_width); config() itself before the first frame.
  [[nodiscard]] const TrackerConfig& effective_config() const;
  /// Whether the Tracker runs the stereo path (process(left, right)).
  [[nodiscard]] bool stereo() const;
  /// The estimator's name ("two-pass", ...; "stereo-odometry" on the stereo path).
  [[nodiscard]] std::string_view estimator_name() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace egotrack
