#include "node.hpp"

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cmath>
#include <mutex>
#include <optional>
#include <vector>
#include <string>
#include <thread>

#include <diagnostic_msgs/DiagnosticArray.h>
#include <egotrack_msgs/Detection2DArray.h>
#include <egotrack_msgs/EgoMotion.h>
#include <fmt/format.h>
#include <image_transport/image_transport.h>
#include <opencv2/imgproc.hpp>
#include <ros/ros.h>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/Image.h>
#include <sensor_msgs/Imu.h>
#include <visualization_msgs/MarkerArray.h>

#include "image_convert.hpp"
#include "messages.hpp"
#include "params.hpp"
#include "pipeline.hpp"

namespace egotrack_ros {

using Clock = std::chrono::steady_clock;

double ms_since(Clock::time_point t0) { return std::chrono::duration<double, std::milli>(Clock::now() - t0).count(); }

// R_camera_imu from ~imu_to_camera (x, y, z, w), normalised.
cv::Matx33d rotation_of(const std::vector<double>& q) {
  const double n = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
  const double x = q[0] / n, y = q[1] / n, z = q[2] / n, w = q[3] / n;
  return {1 - 2 * (y * y + z * z), 2 * (x * y - z * w),     2 * (x * z + y * w),
          2 * (x * y + z * w),     1 - 2 * (x * x + z * z), 2 * (y * z - x * w),
          2 * (x * z - y * w),     2 * (y * z + x * w),     1 - 2 * (x * x + y * y)};
}

struct Node::Impl {
  ros::NodeHandle nh, pnh;
  NodeParams params;
  Pipeline pipeline;

  image_transport::ImageTransport it;
  image_transport::Subscriber image_sub;
  ros::Subscriber info_sub, imu_sub;
  ros::Publisher tracks_pub, ego_pub, markers_pub, diagnostics_pub;
  image_transport::Publisher overlay_pub;
  ros::Timer diagnostics_timer;

  // The mailbox between the image callback and the worker: one waiting image at most.
  std::mutex mailbox_mutex;
  std::condition_variable mailbox_cv;
  sensor_msgs::ImageConstPtr waiting;
  int waiting_index = 0;
  bool stopping = false;

  // Counters, read by the diagnostics timer.
  std::atomic<long> received{0}, processed{0}, dropped{0}, skipped{0}, resets{0}, errors{0};
  std::atomic<double> busy_ms{0.0};
  std::mutex error_mutex;
  std::string last_error;
  std::string last_logged;
  Clock::time_point last_logged_at{};
  long reported_received = 0, reported_processed = 0, reported_dropped = 0, reported_errors = 0;
  double reported_busy_ms = 0.0;
  ros::Time reported_at;

  std::mutex info_mutex;
  sensor_msgs::CameraInfoConstPtr camera_info;
  std::mutex imu_mutex;  // the pipeline's gyroscope readings

  // The worker's own state.
  bool started = false;  // a frame was processed since the start or the last reset
  cv::Size size;
  ros::Time previous_stamp;
  cv::Mat bgr;  // the converted image, reused
  std::optional<std::string> info_problem;  // what the last camera_info check said ("" = fits)
  egotrack_msgs::Detection2DArray tracks_msg;
  egotrack_msgs::EgoMotion ego_msg;
  visualization_msgs::MarkerArray markers_msg;
  sensor_msgs::ImagePtr overlay_msg = boost::make_shared<sensor_msgs::Image>();
  std::thread worker;

  Impl(ros::NodeHandle n, ros::NodeHandle p)
      : nh(std::move(n)), pnh(std::move(p)), pipeline(read_settings(pnh, params), rotation_of(params.imu_to_camera)),
        it(nh) {
    tracks_pub = nh.advertise<egotrack_msgs::Detection2DArray>("tracks", 10);
    ego_pub = nh.advertise<egotrack_msgs::EgoMotion>("ego_motion", 10);
    markers_pub = nh.advertise<visualization_msgs::MarkerArray>("markers", 10);
    diagnostics_pub = nh.advertise<diagnostic_msgs::DiagnosticArray>("diagnostics", 10);
    overlay_pub = it.advertise("overlay", 1);
    worker = std::thread([this] { run(); });
    // The callback only hands the message over, so roscpp's own queue never needs to drop.
    image_sub = it.subscribe("image", 5, &Impl::on_image, this, image_transport::TransportHints("raw", {}, pnh));
    info_sub = nh.subscribe("camera_info", 5, &Impl::on_camera_info, this);
    imu_sub = nh.subscribe("imu", 400, &Impl::on_imu, this);
    reported_at = ros::Time::now();
    diagnostics_timer = nh.createTimer(ros::Duration(params.diagnostics_period), &Impl::on_diagnostics_timer, this);
    ROS_INFO("egotrack_node: %s; listening on %s", pipeline.describe().c_str(), image_sub.getTopic().c_str());
  }

  ~Impl() {
    {
      std::lock_guard lock(mailbox_mutex);
      stopping = true;
    }
    mailbox_cv.notify_all();
    if (worker.joinable()) worker.join();
  }

  // --- callbacks (the spinner's thread) ---------------------------------------------------

  void on_image(const sensor_msgs::ImageConstPtr& msg) {
    {
      std::lock_guard lock(mailbox_mutex);
      const long index = ++received;
      if (waiting) ++dropped;  // replaced before the worker could take it
      waiting = msg;
      waiting_index = static_cast<int>(index);
    }
    mailbox_cv.notify_one();
  }

  void on_camera_info(const sensor_msgs::CameraInfoConstPtr& msg) {
    std::lock_guard lock(info_mutex);
    camera_info = msg;
  }

  void on_imu(const sensor_msgs::ImuConstPtr& msg) {
    const auto& w = msg->angular_velocity;
    std::lock_guard lock(imu_mutex);
    if (!pipeline.add_gyro(msg->header.stamp.toSec(), cv::Vec3d(w.x, w.y, w.z))) {
      ROS_WARN_THROTTLE(5.0, "egotrack_node: imu: a reading older than the last one (stamp %.6f) ignored",
                        msg->header.stamp.toSec());
    }
  }

  void on_diagnostics_timer(const ros::TimerEvent& /*unused*/) {
    const ros::Time now = ros::Time::now();
    const double period = std::max(1e-6, (now - reported_at).toSec());
    const long r = received, p = processed, d = dropped, e = errors;
    const double busy = busy_ms;
    const long dp = p - reported_processed, dd = d - reported_dropped, de = e - reported_errors;
    diagnostic_msgs::DiagnosticArray array;
    array.header.stamp = now;
    diagnostic_msgs::DiagnosticStatus status;
    status.name = ros::this_node::getName() + ": pipeline";
    status.hardware_id = image_sub.getTopic();
    status.level = de > 0 ? diagnostic_msgs::DiagnosticStatus::ERROR
                          : dd > 0 ? diagnostic_msgs::DiagnosticStatus::WARN : diagnostic_msgs::DiagnosticStatus::OK;
    const double mean_ms = dp > 0 ? (busy - reported_busy_ms) / static_cast<double>(dp) : 0.0;
    status.message = fmt::format("{:.1f} images/s in, {:.1f} processed, {} dropped in the last {:.1f} s",
                                 (r - reported_received) / period, dp / period, dd, period);
    auto value = [&](const std::string& key, const std::string& v) {
      diagnostic_msgs::KeyValue kv;
      kv.key = key;
      kv.value = v;
      status.values.push_back(kv);
    };
    value("received", std::to_string(r));
    value("processed", std::to_string(p));
    value("dropped", std::to_string(d));
    value("skipped", std::to_string(skipped.load()));
    value("resets", std::to_string(resets.load()));
    value("errors", std::to_string(e));
    value("mean processing ms", fmt::format("{:.2f}", mean_ms));
    value("total processing ms", fmt::format("{:.1f}", busy));
    {
      std::lock_guard lock(error_mutex);
      value("last error", last_error);
    }
    array.status.push_back(status);
    diagnostics_pub.publish(array);
    if (dd > 0) {
      ROS_WARN("egotrack_node: dropped %ld of %ld images in the last %.1f s (%.1f ms per processed image)", dd,
               r - reported_received, period, mean_ms);
    }
    reported_at = now;
    reported_received = r;
    reported_processed = p;
    reported_dropped = d;
    reported_errors = e;
    reported_busy_ms = busy;
  }

  // --- the worker ---------------------------------------------------------------------------

  void run() {
    for (;;) {
      sensor_msgs::ImageConstPtr msg;
      int index = 0;
      {
        std::unique_lock lock(mailbox_mutex);
        mailbox_cv.wait(lock, [&] { return stopping || waiting; });
        if (stopping) return;
        msg.swap(waiting);
        index = waiting_index;
      }
      const auto t0 = Clock::now();
      try {
        process(*msg, index);
      } catch (const std::exception& e) {
        // Never let one frame end the node: report, start afresh with the next frame.
        report_error(fmt::format("{}: frame {} failed: {}; tracker reset", image_sub.getTopic(), index, e.what()));
        ++resets;
        pipeline.reset();
        started = false;
      }
      busy_ms = busy_ms + ms_since(t0);
    }
  }

  // An error message once per change of text (and every 5 s while it repeats), counted.
  void report_error(const std::string& text) {
    ++errors;
    std::lock_guard lock(error_mutex);
    last_error = text;
    const auto now = Clock::now();
    if (text != last_logged || now - last_logged_at > std::chrono::seconds(5)) {
      ROS_ERROR("egotrack_node: %s", text.c_str());
      last_logged = text;
      last_logged_at = now;
    }
  }

  // The intrinsics for an image of `image_size` from the latest camera_info, or nullopt (with
  // an error once per change when the camera_info does not fit).
  std::optional<cv::Matx33d> intrinsics(cv::Size image_size) {
    sensor_msgs::CameraInfoConstPtr info;
    {
      std::lock_guard lock(info_mutex);
      info = camera_info;
    }
    if (!info) return std::nullopt;
    const cv::Matx33d K(info->K[0], info->K[1], info->K[2], info->K[3], info->K[4], info->K[5], info->K[6],
                        info->K[7], info->K[8]);
    std::string problem;
    if (static_cast<int>(info->width) != image_size.width || static_cast<int>(info->height) != image_size.height) {
      problem = fmt::format("is for {}x{} images, but {} is {}x{}", info->width, info->height, image_sub.getTopic(),
                            image_size.width, image_size.height);
    } else if (!cv::checkRange(K) || !(K(0, 0) > 0) || !(K(1, 1) > 0) || K(2, 2) != 1.0 || K(2, 0) != 0 ||
               K(2, 1) != 0) {
      problem = fmt::format("K [{}] is not a camera matrix (fx, fy > 0, last row 0 0 1)",
                            fmt::join(info->K.begin(), info->K.end(), ", "));
    }
    if (problem != info_problem) {
      info_problem = problem;
      if (!problem.empty()) {
        report_error(fmt::format("{} {}: intrinsics ignored until one fits", info_sub.getTopic(), problem));
      } else {
        ROS_INFO("egotrack_node: %s fits the images (fx %.1f, fy %.1f)", info_sub.getTopic().c_str(), K(0, 0), K(1, 1));
      }
    }
    if (!problem.empty()) return std::nullopt;
    return K;
  }

  void process(const sensor_msgs::Image& msg, int index) {
    if (const std::string problem = to_bgr(msg, bgr); !problem.empty()) {
      ++skipped;
      report_error(fmt::format("{}: {}; frame {} skipped", image_sub.getTopic(), problem, index));
      return;
    }
    if (started && bgr.size() != size) {
      report_error(fmt::format("{}: image size changed from {}x{} to {}x{} at frame {}; tracker reset",
                               image_sub.getTopic(), size.width, size.height, bgr.cols, bgr.rows, index));
      ++resets;
      pipeline.reset();
    }
    size = bgr.size();
    const std::optional<cv::Matx33d> K = intrinsics(size);
    std::optional<cv::Matx33d> rotation;
    {
      std::lock_guard lock(imu_mutex);
      rotation = pipeline.gyro_rotation_to(msg.header.stamp.toSec(), params.imu_max_gap);
    }
    const PipelineOutput& r = pipeline.process(bgr, index, msg.header.stamp.toSec(), image_sub.getTopic(), K, rotation);
    started = true;
    if (r.restarted) {
      ROS_INFO("egotrack_node: intrinsics changed at frame %d; tracker restarted", index);
      ++resets;
    }
    ++processed;
    publish(msg.header, r, K);
    previous_stamp = msg.header.stamp;
  }

  void publish(const std_msgs::Header& header, const PipelineOutput& r, const std::optional<cv::Matx33d>& K) {
    if (!r.first) {
      fill_ego_motion(r.ego, header, previous_stamp, static_cast<unsigned>(dropped.load()), ego_msg);
      ego_pub.publish(ego_msg);
    }
    fill_tracks(r.tracks, header, tracks_msg);
    tracks_pub.publish(tracks_msg);
    if (markers_pub.getNumSubscribers() > 0) {
      fill_markers(r.tracks, header, size, K, params.marker_depth, markers_msg);
      markers_pub.publish(markers_msg);
    }
    if (overlay_pub.getNumSubscribers() > 0) {
      overlay_msg->header = header;
      to_message(pipeline.render(), *overlay_msg);
      overlay_pub.publish(overlay_msg);
      // A fresh message next time: subscribers in this process may still hold this one.
      overlay_msg = boost::make_shared<sensor_msgs::Image>();
    }
  }
};

Node::Node(ros::NodeHandle nh, ros::NodeHandle private_nh)
    : impl_(std::make_unique<Impl>(std::move(nh), std::move(private_nh))) {}
Node::~Node() = default;

}  // namespace egotrack_ros
