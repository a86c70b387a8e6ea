#pragma once
/// @file bag_source.hpp
/// A rosbag's image topic as a frame source: `egotrack track BAG.bag --topic T` (ros preset).

#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "egotrack/io/image_source.hpp"

namespace egotrack_ros {

/// Opens `topic` (sensor_msgs/Image, encodings as the node reads them) of the bag `bag`.
/// Frames come in the bag's order, stamped with their header's time (the bag's receive time
/// where the header has none); an image in an encoding that cannot be read is reported as
/// unreadable (skipped with a warning, an error with --strict). Throws egotrack::InputError
/// naming the bag when it cannot be opened, when it has no such topic (the message lists its
/// image topics) or when the topic is not sensor_msgs/Image.
[[nodiscard]] std::unique_ptr<egotrack::ImageSource> open_bag_topic(const std::filesystem::path& bag,
                                                                     const std::string& topic);

/// The sensor_msgs/Image topics of a bag, sorted; throws InputError when it cannot be opened.
[[nodiscard]] std::vector<std::string> bag_image_topics(const std::filesystem::path& bag);

}  // namespace egotrack_ros
