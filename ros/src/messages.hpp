#pragma once
// The node's outgoing messages, built from one TrackerResult.

#include <optional>
#include <vector>

#include <egotrack_msgs/Detection2DArray.h>
#include <egotrack_msgs/EgoMotion.h>
#include <std_msgs/Header.h>
#include <visualization_msgs/MarkerArray.h>

#include "pipeline.hpp"

namespace egotrack_ros {

/// The confirmed tracks as vision_msgs-shaped detections: bbox centre and size in pixels,
/// tracking_id the track id, one result (class 0, score = the track's confidence).
void fill_tracks(const std::vector<TrackBox>& tracks, const std_msgs::Header& header,
                 egotrack_msgs::Detection2DArray& out);

/// The ego-motion of a frame (previous processed frame -> this one); `dropped` the count so far.
void fill_ego_motion(const EgoResult& ego, const std_msgs::Header& header, const ros::Time& previous,
                     unsigned dropped, egotrack_msgs::EgoMotion& out);

/// rviz markers in the image's frame: each confirmed track's box as a line loop on the plane
/// `depth` metres in front of the camera (through K, or a 90 degree field of view without K),
/// with its id as text; the first marker clears the previous frame's.
void fill_markers(const std::vector<TrackBox>& tracks, const std_msgs::Header& header, cv::Size image,
                  const std::optional<cv::Matx33d>& K, double depth, visualization_msgs::MarkerArray& out);

}  // namespace egotrack_ros
