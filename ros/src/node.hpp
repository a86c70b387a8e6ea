#pragma once
// egotrack_node: images in, tracks, ego-motion, rviz markers and the particle overlay out.
//
// Topics (relative to the node's namespace; remap as usual):
//   in:  image (sensor_msgs/Image, image_transport, ~image_transport), camera_info
//        (sensor_msgs/CameraInfo), imu (sensor_msgs/Imu)
//   out: tracks (egotrack_msgs/Detection2DArray), ego_motion (egotrack_msgs/EgoMotion),
//        markers (visualization_msgs/MarkerArray), overlay (sensor_msgs/Image, rendered only
//        while subscribed), diagnostics (diagnostic_msgs/DiagnosticArray: received, processed,
//        dropped, skipped, resets, the last error)
//
// One worker thread runs the Tracker; the image callback only hands the message over. A frame
// that arrives while another waits replaces it (a mailbox of one) and counts as dropped, so
// the node always works on the newest image and never falls behind.

#include <memory>

#include <ros/node_handle.h>

namespace egotrack_ros {

class Node {
 public:
  /// Reads the parameters (throws egotrack::ConfigError / InputError as the program does for
  /// the same key and value), advertises and subscribes, and starts the worker.
  Node(ros::NodeHandle nh, ros::NodeHandle private_nh);
  ~Node();
  Node(const Node&) = delete;
  Node& operator=(const Node&) = delete;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace egotrack_ros
