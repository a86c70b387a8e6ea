#include "params.hpp"

#include <algorithm>
#include <charconv>

#include <fmt/format.h>
#include <ros/param.h>

#include "egotrack/core/error.hpp"

namespace egotrack_ros {

const std::vector<std::string>& node_param_names() {
  static const std::vector<std::string> names{"config",          "imu_to_camera",      "imu_max_gap",
                                              "marker_depth",    "diagnostics_period", "image_transport"};
  return names;
}

namespace {

std::string number_text(double v) {
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);  // shortest round-trip form
  return std::string(buf, r.ptr);
}

std::string quoted(const std::string& s) {
  std::string out = "\"";
  for (const char c : s) {
    if (c == '"' || c == '\\') out += '\\';
    out += c;
  }
  return out + "\"";
}

std::string scalar_text(XmlRpc::XmlRpcValue& v, bool text, const std::string& key) {
  using XmlRpc::XmlRpcValue;
  switch (v.getType()) {
    case XmlRpcValue::TypeBoolean:
      return static_cast<bool>(v) ? "true" : "false";
    case XmlRpcValue::TypeInt:
      return std::to_string(static_cast<int>(v));
    case XmlRpcValue::TypeDouble:
      return number_text(static_cast<double>(v));
    case XmlRpcValue::TypeString: {
      const std::string s = static_cast<std::string>(v);
      // Text keys are strings whatever they hold; other kinds parse the text as the file would.
      return text ? quoted(s) : s;
    }
    default:
      throw egotrack::ConfigError(fmt::format("{}: expected a single value, got {}", key,
                                              v.getType() == XmlRpcValue::TypeArray ? "a list" : "a map"),
                                  key);
  }
}

}  // namespace

std::string yaml_text(const XmlRpc::XmlRpcValue& value, bool text, const std::string& key) {
  XmlRpc::XmlRpcValue v = value;  // XmlRpcValue's accessors are not const
  if (v.getType() != XmlRpc::XmlRpcValue::TypeArray) return scalar_text(v, text, key);
  std::string out = "[";
  for (int i = 0; i < v.size(); ++i) {
    if (i > 0) out += ", ";
    out += scalar_text(v[i], text, key);
  }
  return out + "]";
}

namespace {

template <class T>
void read_node_param(const ros::NodeHandle& nh, const std::string& name, T& value) {
  if (nh.hasParam(name) && !nh.getParam(name, value)) {
    throw egotrack::ConfigError(fmt::format("~{}: wrong type", name));
  }
}

}  // namespace

PipelineSettings read_settings(const ros::NodeHandle& private_nh, NodeParams& node) {
  read_node_param(private_nh, "config", node.config_file);
  read_node_param(private_nh, "imu_to_camera", node.imu_to_camera);
  read_node_param(private_nh, "imu_max_gap", node.imu_max_gap);
  read_node_param(private_nh, "marker_depth", node.marker_depth);
  read_node_param(private_nh, "diagnostics_period", node.diagnostics_period);
  if (node.imu_to_camera.size() != 4) {
    throw egotrack::ConfigError(fmt::format("~imu_to_camera: expected a quaternion [x, y, z, w], got {} numbers",
                                            node.imu_to_camera.size()));
  }
  if (!(node.imu_max_gap > 0)) throw egotrack::ConfigError("~imu_max_gap must be positive");
  if (!(node.diagnostics_period > 0)) throw egotrack::ConfigError("~diagnostics_period must be positive");
  if (!(node.marker_depth > 0)) throw egotrack::ConfigError("~marker_depth must be positive");

  // The file first, as --config; then each private parameter, as --set.
  PipelineSettings settings;
  settings.config_file = node.config_file;
  // Every private parameter (leaves: the parameter server lists each nested value by its full
  // name), so that a misspelt key is refused as the program refuses it, not silently ignored.
  std::vector<std::string> names;
  ros::param::getParamNames(names);
  const std::string prefix = private_nh.getNamespace() + "/";
  std::sort(names.begin(), names.end());
  for (const std::string& full : names) {
    if (full.rfind(prefix, 0) != 0) continue;
    const std::string name = full.substr(prefix.size());
    const auto& own = node_param_names();
    if (std::any_of(own.begin(), own.end(), [&](const std::string& p) { return name == p || name.rfind(p + "/", 0) == 0; }))
      continue;
    std::string key = name;
    std::replace(key.begin(), key.end(), '/', '.');
    XmlRpc::XmlRpcValue value;
    if (!private_nh.getParam(name, value)) continue;
    // An unknown key goes to set_config_value too: its message names it and suggests the closest.
    settings.sets.emplace_back(key, yaml_text(value, config_key_is_text(key), key));
  }
  return settings;
}

}  // namespace egotrack_ros
