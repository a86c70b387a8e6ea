#pragma once
// Where `egotrack track` reads its frames from: a folder, a video, or (in the ROS build) a
// rosbag's image topic.

#include <filesystem>
#include <string>

#include "egotrack/io/frame_sequence.hpp"

namespace egotrack::cli {

/// Whether `input` names a rosbag (by its .bag extension).
[[nodiscard]] bool is_rosbag(const std::filesystem::path& input);

/// The frames of `input` with `options`: with `topic` (--topic), that image topic of the rosbag
/// `input`, stamped with its messages' times. Throws ConfigError for --topic in a build without
/// ROS (or --topic with an input that is not a rosbag), InputError for a rosbag without --topic
/// (naming its image topics) or with a topic it does not have.
[[nodiscard]] FrameSequence open_frames(const std::filesystem::path& input, const std::string& topic,
                                        const FrameSequenceOptions& options);

}  // namespace egotrack::cli
