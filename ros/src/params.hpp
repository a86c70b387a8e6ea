#pragma once
// The node's configuration from the parameter server: every key of `egotrack config --dump` is
// the private parameter of the same path ("filter.n_max" is ~filter/n_max), over the YAML file
// of ~config, over the defaults; the same order as the program's --config FILE --set KEY=VALUE.

#include <string>
#include <vector>

#include <ros/node_handle.h>

#include "pipeline.hpp"

namespace egotrack_ros {

/// The node's own private parameters (not configuration keys).
struct NodeParams {
  std::string config_file;           ///< ~config: a YAML configuration file.
  std::vector<double> imu_to_camera{0, 0, 0, 1};  ///< ~imu_to_camera: quaternion x, y, z, w of R_camera_imu.
  double imu_max_gap = 0.1;          ///< ~imu_max_gap: seconds without an IMU reading that void the prior.
  double marker_depth = 2.0;         ///< ~marker_depth: metres in front of the camera the rviz boxes are drawn at.
  double diagnostics_period = 1.0;   ///< ~diagnostics_period: seconds between diagnostics messages.
};

/// The names of NodeParams (and ~image_transport, which image_transport reads itself).
[[nodiscard]] const std::vector<std::string>& node_param_names();

/// The YAML text set_config_value takes for one parameter value of a key (`text`: a key whose
/// values are text, so strings are quoted). Throws egotrack::ConfigError naming the key when
/// the value has no such form (a map for a number).
[[nodiscard]] std::string yaml_text(const XmlRpc::XmlRpcValue& value, bool text, const std::string& key);

/// Reads NodeParams and the configuration's sources from `private_nh`: ~config, then every
/// other private parameter as a key=value in name order. Every one must be a node parameter or
/// a key; Pipeline's constructor then throws egotrack::ConfigError with the message the program
/// gives for the same key and value (unknown key with a suggestion, wrong type, out of range, a
/// rule across keys), or egotrack::InputError naming an unreadable ~config file.
[[nodiscard]] PipelineSettings read_settings(const ros::NodeHandle& private_nh, NodeParams& node);

}  // namespace egotrack_ros
