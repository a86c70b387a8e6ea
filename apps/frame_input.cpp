#include "frame_input.hpp"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "egotrack/core/error.hpp"
#ifdef EGOTRACK_WITH_ROS
#include "egotrack_ros/bag_source.hpp"
#endif

namespace egotrack::cli {

bool is_rosbag(const std::filesystem::path& input) { return input.extension() == ".bag"; }

FrameSequence open_frames(const std::filesystem::path& input, const std::string& topic,
                          const FrameSequenceOptions& options) {
  if (topic.empty() && !is_rosbag(input)) return FrameSequence(input, options);
  if (!is_rosbag(input)) {
    throw ConfigError(fmt::format("--topic {}: {} is not a rosbag (.bag)", topic, input.string()));
  }
#ifdef EGOTRACK_WITH_ROS
  if (topic.empty()) {
    const auto topics = egotrack_ros::bag_image_topics(input);
    throw InputError(fmt::format("{}: a rosbag: name its image topic with --topic (sensor_msgs/Image topics: {})",
                                 input.string(), topics.empty() ? "none" : fmt::format("{}", fmt::join(topics, ", "))));
  }
  return FrameSequence(egotrack_ros::open_bag_topic(input, topic), input, options);
#else
  throw ConfigError(fmt::format("{}: reading rosbags needs the ROS build (cmake --preset ros, README.md \"ROS\")",
                                input.string()));
#endif
}

}  // namespace egotrack::cli
