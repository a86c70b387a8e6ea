// The C++20 side of the node (pipeline.hpp says why there are two).
#include "pipeline.hpp"

#include <algorithm>

#include <fmt/format.h>
#include <opencv2/imgproc.hpp>

#include "egotrack/config.hpp"
#include "egotrack/core/error.hpp"
#include "egotrack/core/camera.hpp"
#include "egotrack/registration/imu_prior.hpp"
#include "egotrack/tracker.hpp"
#include "egotrack/video/render.hpp"

namespace egotrack_ros {

bool config_key_is_text(const std::string& key) {
  const auto& keys = egotrack::config_keys();
  const auto it = std::find_if(keys.begin(), keys.end(), [&](const egotrack::ConfigKey& k) { return k.key == key; });
  return it != keys.end() && it->kind == egotrack::ValueKind::Text;
}

namespace {

egotrack::Config build_config(const PipelineSettings& s) {
  egotrack::Config config = s.config_file.empty() ? egotrack::Config{} : egotrack::load_config(s.config_file);
  for (const auto& [key, value] : s.sets) {
    try {
      egotrack::set_config_value(config, key, value);
    } catch (const egotrack::ConfigError& e) {
      // Named by the parameter that set it, as the program names its --set.
      std::string param = key;
      std::replace(param.begin(), param.end(), '.', '/');
      throw egotrack::ConfigError(fmt::format("~{}: {}", param, e.what()), e.key());
    }
  }
  egotrack::validate(config);
  return config;
}

}  // namespace

struct Pipeline::Impl {
  egotrack::Config config;
  egotrack::GyroIntegrator gyro;
  std::optional<egotrack::Tracker> tracker;
  egotrack::Sensors sensors;
  egotrack::Frame frames[2];  // ping-pong: the Tracker keeps a shallow copy of the previous one
  int slot = 0;
  const egotrack::Frame* last = nullptr;
  const egotrack::TrackerResult* result = nullptr;
  std::optional<egotrack::Renderer> renderer;
  PipelineOutput out;

  Impl(const PipelineSettings& s, const cv::Matx33d& R_ci) : config(build_config(s)), gyro(R_ci) {
    (void)egotrack::Tracker(config);  // what the Tracker refuses (sensors aside) fails at start-up
  }
};

Pipeline::Pipeline(const PipelineSettings& settings, const cv::Matx33d& R_camera_imu)
    : impl_(std::make_unique<Impl>(settings, R_camera_imu)) {}
Pipeline::~Pipeline() = default;

std::string Pipeline::describe() const {
  const auto& c = impl_->config;
  return fmt::format("estimator {}, evidence {}, {} threads", egotrack::to_string(c.ego.kind),
                     egotrack::to_string(c.evidence.kind), c.threads);
}

bool Pipeline::uses_intrinsics() const { return impl_->config.ego.kind == egotrack::EstimatorKind::Epipolar; }

bool Pipeline::add_gyro(double time, const cv::Vec3d& omega) { return impl_->gyro.add({time, omega}); }

std::optional<cv::Matx33d> Pipeline::gyro_rotation_to(double stamp, double max_gap) {
  return impl_->gyro.rotation_to(stamp, max_gap);
}

const PipelineOutput& Pipeline::process(const cv::Mat& bgr, int index, double stamp, const std::string& source,
                                        const std::optional<cv::Matx33d>& K,
                                        const std::optional<cv::Matx33d>& rotation) {
  Impl& d = *impl_;
  egotrack::Frame& frame = d.frames[d.slot];
  d.slot ^= 1;
  bgr.copyTo(frame.color);
  cv::cvtColor(frame.color, frame.gray, cv::COLOR_BGR2GRAY);
  frame.index = index;
  frame.timestamp = stamp;
  frame.source = source;

  // The epipolar estimator takes the camera's intrinsics and the gyroscope's rotation.
  egotrack::Sensors wanted;
  if (uses_intrinsics() && K) {
    wanted.intrinsics = K;
    wanted.imu_per_frame = true;
  }
  const bool changed = wanted.imu_per_frame != d.sensors.imu_per_frame ||
                       (wanted.intrinsics && d.sensors.intrinsics && *wanted.intrinsics != *d.sensors.intrinsics);
  d.out.restarted = d.tracker && changed;
  if (!d.tracker || changed) {
    d.sensors = wanted;
    d.tracker.emplace(d.config, d.sensors);
  }
  if (d.sensors.imu_per_frame) {
    d.tracker->set_motion_prior(rotation ? std::optional(egotrack::MotionPrior{{*rotation, {}}, false}) : std::nullopt);
  }

  const egotrack::TrackerResult& r = d.tracker->process(frame);
  d.last = &frame;
  d.result = &r;
  d.out.first = r.first;
  d.out.ego = EgoResult{r.ego.ok, std::string(egotrack::to_string(r.ego.warp.model)), r.ego.warp.H_cur_prev,
                        r.ego.inliers, r.ego.rms};
  d.out.tracks.clear();
  for (const egotrack::Track& t : r.tracks) {
    if (t.state != egotrack::TrackState::Confirmed) continue;
    d.out.tracks.push_back(
        TrackBox{t.id, t.box.x, t.box.y, t.box.width, t.box.height, t.confidence, egotrack::track_color(t.id)});
  }
  return d.out;
}

const cv::Mat& Pipeline::render() {
  Impl& d = *impl_;
  if (!d.renderer) d.renderer.emplace(d.config.render);
  const egotrack::TrackerResult& r = *d.result;
  egotrack::RenderInput in{*d.last};
  in.evidence = r.evidence;
  in.particles = r.particles;
  in.clusters = r.clusters;
  in.tracks = r.tracks;
  in.ego = r.first ? nullptr : &r.ego;
  return d.renderer->render(in);
}

void Pipeline::reset() {
  impl_->tracker.reset();
  impl_->result = nullptr;
}

}  // namespace egotrack_ros
