#include "egotrack/tracker.hpp"

#include <algorithm>
#include <cmath>
#include <optional>
#include <utility>

#include <fmt/format.h>
#include <tbb/global_control.h>

#include "core/config_walk.hpp"
#include "core/frame_checks.hpp"
#include "egotrack/core/error.hpp"
#include "egotrack/core/timing.hpp"
#include "egotrack/evidence/ghost_suppression.hpp"
#include "egotrack/registration/epipolar.hpp"
#include "egotrack/registration/estimator.hpp"
#include "egotrack/tracking/clustering.hpp"
#include "egotrack/tracking/particle_filter.hpp"
#include "egotrack/tracking/particle_model.hpp"
#include "egotrack/tracking/track_manager.hpp"

namespace egotrack {

void validate(const TrackerConfig& c) { config_walk::check_keys(c); }

double pixel_scale(const TrackerConfig& config, int width) {
  return config.pixel_scale_width > 0 && width > 0 ? static_cast<double>(width) / config.pixel_scale_width : 1.0;
}

TrackerConfig scaled_to_width(const TrackerConfig& config, int width) {
  const double scale = pixel_scale(config, width);
  return scale == 1.0 ? config : config_walk::scale_sizes(config, scale);
}

std::vector<Track> TrackerResult::confirmed() const {
  std::vector<Track> out;
  for (const auto& t : tracks) {
    if (t.state == TrackState::Confirmed) out.push_back(t);
  }
  return out;
}

namespace {

/// K must be the intrinsics of the frames as processed: a principal point outside the frame
/// (K of another image size, or of the frames before a resize) would make every epipolar line
/// wrong without any error.
void check_intrinsics(const cv::Matx33d& K, cv::Size calibrated, const Frame& frame) {
  if (!calibrated.empty() && calibrated != frame.size()) {
    throw InputError(fmt::format("{}: the intrinsics are for {}x{} frames, these are {}x{} (scale K to the frames "
                                 "as processed)",
                                 frame.source, calibrated.width, calibrated.height, frame.size().width,
                                 frame.size().height));
  }
  const double w = frame.size().width, h = frame.size().height;
  if (!(K(0, 0) > 0) || !(K(1, 1) > 0) || !(K(0, 2) > 0) || !(K(0, 2) < w) || !(K(1, 2) > 0) || !(K(1, 2) < h)) {
    throw InputError(fmt::format("{}: the intrinsics (fx {:.1f}, fy {:.1f}, cx {:.1f}, cy {:.1f}) do not fit the "
                                 "{}x{} frames (K of another image size?)",
                                 frame.source, K(0, 0), K(1, 1), K(0, 2), K(1, 2), frame.size().width,
                                 frame.size().height));
  }
}

}  // namespace

struct Tracker::Impl {
  TrackerConfig config;
  TrackerConfig effective;  // config scaled to the frames' width, from the first filter step
  std::optional<tbb::global_control> thread_limit;
  Sensors sensors;
  std::unique_ptr<EgoMotionEstimator> estimator;  // null on the stereo path
  std::optional<StereoPipeline> stereo;
  std::unique_ptr<EvidenceModel> evidence_model;
  std::optional<DefaultParticleFilter> filter;
  std::optional<ParticleClusterer> clusterer;  // built with the filter, from `effective` and `step`
  std::optional<TrackManager> track_manager;
  Frame prev;
  TrackerResult result;
  std::vector<cv::Rect2d> excluded;  // regions of prev the estimator leaves out
  std::optional<MotionPrior> prior;  // a live IMU's motion for the next process(frame)
  std::optional<GhostSuppression> ghosts;  // ghost_suppression with the difference evidence
  std::vector<SpawnHint> hints;  // the last frame's clusters with a measured own shift (step > 1)
  double step = 1.0;             // frames between processed frames, from the first pair

  Impl(const TrackerConfig& c, const Sensors& s, std::unique_ptr<EgoMotionEstimator> external)
      : config((validate(c), c)),
        effective(config),
        sensors(s),
        evidence_model(make_evidence_model(config.evidence, config.compensation)) {
    if (config.ghost_suppression && config.evidence.kind == EvidenceKind::Difference) {
      ghosts.emplace(config.evidence, config.compensation);
    }
    if (external) {
      estimator = std::move(external);
    } else if (sensors.stereo) {
      stereo.emplace(config.stereo, *sensors.stereo);
    } else {
      estimator = make_mono_estimator();
    }
    if (config.threads > 0) {
      thread_limit.emplace(tbb::global_control::max_allowed_parallelism, static_cast<std::size_t>(config.threads));
    }
  }

  // The estimator the configuration names; with intrinsics (and an IMU log), the epipolar one
  // with the essential matrix (and the IMU's prior).
  std::unique_ptr<EgoMotionEstimator> make_mono_estimator() const {
    const bool imu = !sensors.imu.empty() || sensors.imu_per_frame;
    if (!imu && !sensors.intrinsics) return make_estimator(config.ego);
    if (!sensors.intrinsics) throw ConfigError("Sensors: an IMU log needs the camera's intrinsics");
    if (config.ego.kind != EstimatorKind::Epipolar) {
      throw ConfigError(fmt::format("ego.kind ({}) must be epipolar to use {}", to_string(config.ego.kind),
                                    sensors.imu.empty() ? "the intrinsics" : "an IMU log"));
    }
    return make_epipolar_estimator(config.ego, sensors.intrinsics, sensors.imu);
  }

  const TrackerResult& process(const Frame& left, const Frame& right) {
    if (!stereo) throw ConfigError("Tracker: process(left, right) needs a stereo calibration (Sensors::stereo)");
    const StereoResult& s = stereo->process(left, right);
    if (s.first) {
      auto& r = result;
      r = TrackerResult{};
      r.frame = left.index;
      r.stereo = &s;
      return r;
    }
    const TrackerResult& r = process(left, s.ego, *s.evidence);
    result.stereo = &s;
    return r;
  }

  const TrackerResult& process(const Frame& frame) {
    if (stereo) throw ConfigError("Tracker: built for stereo (Sensors::stereo): call process(left, right)");
    check_next_frame(prev, frame, "tracker");
    auto& r = result;
    r.frame = frame.index;
    r.times = {};
    r.clusters.clear();
    if (prev.empty()) {
      if (sensors.intrinsics) check_intrinsics(*sensors.intrinsics, sensors.intrinsics_size, frame);
      r.tracks.clear();
      r.backfill.clear();
      r.first = true;
      r.ego = EgoMotion{};
      r.evidence = nullptr;
      r.particles.clear();
      prior.reset();  // no pair yet: a prior given before the first frame is meaningless
      prev = frame;
      return r;
    }
    r.first = false;

    auto t0 = Clock::now();
    if (config.exclude_tracked) {
      // r.tracks still holds the previous frame's tracks, in prev's pixels.
      excluded.clear();
      const double m = config.exclude_margin;
      for (const Track& t : r.tracks) {
        if (t.state != TrackState::Confirmed) continue;
        excluded.emplace_back(t.box.x - m * t.box.width, t.box.y - m * t.box.height, (1 + 2 * m) * t.box.width,
                              (1 + 2 * m) * t.box.height);
      }
      estimator->set_excluded_regions(excluded);
    }
    if (sensors.imu_per_frame) estimator->set_motion_prior(std::exchange(prior, std::nullopt));
    r.ego = estimator->estimate(prev, frame);
    r.times.ego = ms_since(t0);

    t0 = Clock::now();
    const MotionEvidence* evidence = &evidence_model->compute(prev, frame, r.ego);
    if (ghosts) evidence = &ghosts->apply(*evidence, prev, frame, r.ego);
    r.times.compensation = ms_since(t0);

    filter_cluster_track(frame, *evidence);
    prev = frame;
    return r;
  }

  const TrackerResult& process(const Frame& frame, const EgoMotion& ego, const MotionEvidence& evidence) {
    if (evidence.size() != frame.size()) {
      throw InputError(fmt::format("{}: evidence {}x{} differs from the frame's size {}x{}", frame.source,
                                   evidence.size().width, evidence.size().height, frame.size().width,
                                   frame.size().height));
    }
    auto& r = result;
    r.frame = frame.index;
    r.times = {};
    r.clusters.clear();
    r.tracks.clear();
    r.first = false;
    r.ego = ego;
    r.stereo = nullptr;
    filter_cluster_track(frame, evidence);
    return r;
  }

  void filter_cluster_track(const Frame& frame, const MotionEvidence& evidence) {
    auto& r = result;
    r.evidence = &evidence;
    auto t0 = Clock::now();
    if (!filter) {
      // The motion model and the gates are per processed frame in pixels: at a stride (or a
      // source that drops frames) objects move `step` frames' worth between two of them.
      // Velocity noise and gate scale with the step, position noise as a random walk
      // (sqrt), smoothing as its power, the hits to confirm as its inverse; measured from the
      // first pair's frame numbers (docs/tracking.md, "Big steps").
      // Sizes in the scene's pixels follow the frames' width (pixel_scale_width).
      effective = scaled_to_width(config, frame.size().width);
      step = std::clamp(prev.empty() ? 1.0 : static_cast<double>(frame.index - prev.index), 1.0, 30.0);
      ParticleFilterConfig fc = effective.filter;
      TrackManagerConfig tc = effective.tracks;
      if (step > 1.0) {
        fc.position_noise *= std::sqrt(step);
        fc.velocity_noise *= step;
        fc.bin_velocity *= step;
        tc.gate *= step;
        // confirm_hits asks for an object seen over that many frames; at a step each hit
        // carries `step` frames of evidence, so fewer hits cover the same time (3 hits: 2 at
        // step 2, 1 from step 3, the own-speed test still waiting for the second).
        tc.confirm_hits = std::max(1, static_cast<int>(std::ceil(tc.confirm_hits / step)));
        // The box and velocity smoothing is an exponential average per frame: over `step`
        // frames the old estimate's weight is box_smoothing^step (0.5^6 = 0.016), as the
        // prediction of a box `step` frames ahead is worth that much less.
        tc.box_smoothing = std::pow(tc.box_smoothing, step);
      }
      track_manager.emplace(tc);
      // The own shift is searched around the particles' velocity, which fresh particles do
      // not know: at a step the search covers the motion over it (motion_search x step).
      clusterer.emplace(effective.cluster, static_cast<int>(step));
      filter.emplace(make_default_filter(fc));
    }
    // Fresh particles on an object whose own shift the last frame measured start with it: carry
    // its box through the ego-motion and one more shift (constant velocity). Only at a step: the
    // stationary spread fresh particles get otherwise (2.3 px x step) is then far wider than
    // the object's motion; at step 1 it is about that motion, and an integer shift is coarser
    // (measured: stride 1 F1 -0.007 to -0.009 with hints, docs/tracking.md "Big steps").
    if (r.ego.ok) {
      for (SpawnHint& h : hints) {
        const cv::Point2f c(h.box.x + 0.5f * h.box.width, h.box.y + 0.5f * h.box.height);
        const cv::Point2d m = r.ego.warp.map(cv::Point2d(c)) + cv::Point2d(h.velocity);
        h.box.x = static_cast<float>(m.x) - 0.5f * h.box.width;
        h.box.y = static_cast<float>(m.y) - 0.5f * h.box.height;
      }
    } else {
      hints.clear();
    }
    filter->model().set_spawn_hints(hints);
    filter->step(r.ego, evidence);
    to_particles(*filter, r.particles);
    r.times.filter = ms_since(t0);

    t0 = Clock::now();
    clusterer->set_camera_motion(r.ego.ok ? std::optional<Warp>(r.ego.warp) : std::nullopt);
    clusterer->cluster(r.particles, evidence, r.clusters);
    hints.clear();
    for (const Cluster& c : r.clusters) {
      if (c.shift_measured && step > 1.0) hints.push_back({cv::Rect2f(c.box), cv::Point2f(c.shift)});
    }
    r.times.clusters = ms_since(t0);

    t0 = Clock::now();
    r.tracks = track_manager->update(r.clusters, r.ego, frame.index, frame.size(),
                                    prev.empty() ? 0 : std::max(1, frame.index - prev.index));
    r.backfill.assign(track_manager->backfilled().begin(), track_manager->backfilled().end());
    r.times.tracks = ms_since(t0);
  }
};

Tracker::Tracker(const TrackerConfig& config, const Sensors& sensors)
    : impl_(std::make_unique<Impl>(config, sensors, nullptr)) {}
Tracker::Tracker(const TrackerConfig& config, std::unique_ptr<EgoMotionEstimator> estimator)
    : impl_(estimator ? std::make_unique<Impl>(config, Sensors{}, std::move(estimator))
                      : throw ConfigError("Tracker: the external estimator is null")) {}
Tracker::~Tracker() = default;
Tracker::Tracker(Tracker&&) noexcept = default;
Tracker& Tracker::operator=(Tracker&&) noexcept = default;

const TrackerResult& Tracker::process(const Frame& frame) { return impl_->process(frame); }
const TrackerResult& Tracker::process(const Frame& left, const Frame& right) { return impl_->process(left, right); }
const TrackerResult& Tracker::process(const Frame& frame, const EgoMotion& ego_cur_prev, const MotionEvidence& evidence) {
  return impl_->process(frame, ego_cur_prev, evidence);
}

void Tracker::set_motion_prior(const std::optional<MotionPrior>& prior) {
  if (impl_->sensors.imu_per_frame) impl_->prior = prior;
}

void Tracker::reset() {
  // Keep the estimator (it may have been built by the caller); renew every other stage.
  auto estimator = std::move(impl_->estimator);
  impl_ = std::make_unique<Impl>(impl_->config, impl_->sensors, std::move(estimator));
}

const TrackerConfig& Tracker::config() const { return impl_->config; }
const TrackerConfig& Tracker::effective_config() const { return impl_->effective; }
bool Tracker::stereo() const { return impl_->stereo.has_value(); }
std::string_view Tracker::estimator_name() const {
  return impl_->estimator ? impl_->estimator->name() : std::string_view("stereo-odometry");
}

}  // namespace egotrack
