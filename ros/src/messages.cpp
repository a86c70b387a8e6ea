#include "messages.hpp"

#include <string>


namespace egotrack_ros {

void fill_tracks(const std::vector<TrackBox>& tracks, const std_msgs::Header& header,
                 egotrack_msgs::Detection2DArray& out) {
  out.header = header;
  out.detections.clear();
  for (const TrackBox& t : tracks) {
    egotrack_msgs::Detection2D d;
    d.header = header;
    d.bbox.center.x = t.x + t.width / 2;
    d.bbox.center.y = t.y + t.height / 2;
    d.bbox.center.theta = 0;
    d.bbox.size_x = t.width;
    d.bbox.size_y = t.height;
    egotrack_msgs::ObjectHypothesisWithPose h;
    h.id = 0;
    h.score = t.confidence;
    d.results.push_back(h);
    d.is_tracking = true;
    d.tracking_id = std::to_string(t.id);
    out.detections.push_back(std::move(d));
  }
}

void fill_ego_motion(const EgoResult& ego, const std_msgs::Header& header, const ros::Time& previous, unsigned dropped,
                     egotrack_msgs::EgoMotion& out) {
  out.header = header;
  out.previous_stamp = previous;
  out.ok = ego.ok;
  out.model = ego.model;
  out.dropped = dropped;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) out.homography[static_cast<std::size_t>(3 * r + c)] = ego.H_cur_prev(r, c);
  }
  out.inliers = ego.inliers;
  out.rms = ego.rms;
}

void fill_markers(const std::vector<TrackBox>& tracks, const std_msgs::Header& header, cv::Size image,
                  const std::optional<cv::Matx33d>& K, double depth, visualization_msgs::MarkerArray& out) {
  out.markers.clear();
  visualization_msgs::Marker clear;
  clear.header = header;
  clear.ns = "egotrack";
  clear.action = visualization_msgs::Marker::DELETEALL;
  out.markers.push_back(clear);
  // Without intrinsics: a pinhole with a 90 degree horizontal field of view, centred.
  const cv::Matx33d Kinv =
      (K ? *K : cv::Matx33d(image.width / 2.0, 0, image.width / 2.0, 0, image.width / 2.0, image.height / 2.0, 0, 0, 1))
          .inv();
  auto point = [&](double u, double v) {
    const cv::Vec3d ray = Kinv * cv::Vec3d(u, v, 1.0);
    geometry_msgs::Point p;
    p.x = ray[0] / ray[2] * depth;
    p.y = ray[1] / ray[2] * depth;
    p.z = depth;
    return p;
  };
  int id = 0;
  for (const TrackBox& t : tracks) {
    const cv::Scalar& bgr = t.colour;
    std_msgs::ColorRGBA colour;
    colour.r = static_cast<float>(bgr[2] / 255.0);
    colour.g = static_cast<float>(bgr[1] / 255.0);
    colour.b = static_cast<float>(bgr[0] / 255.0);
    colour.a = 1.0F;
    visualization_msgs::Marker box;
    box.header = header;
    box.ns = "egotrack";
    box.id = id++;
    box.type = visualization_msgs::Marker::LINE_STRIP;
    box.action = visualization_msgs::Marker::ADD;
    box.pose.orientation.w = 1.0;
    box.scale.x = 0.01 * depth;
    box.color = colour;
    const double x0 = t.x, y0 = t.y, x1 = t.x + t.width, y1 = t.y + t.height;
    box.points = {point(x0, y0), point(x1, y0), point(x1, y1), point(x0, y1), point(x0, y0)};
    out.markers.push_back(box);
    visualization_msgs::Marker label = box;
    label.id = id++;
    label.type = visualization_msgs::Marker::TEXT_VIEW_FACING;
    label.points.clear();
    label.pose.position = point(x0, y0);
    label.scale.x = 0;
    label.scale.z = 0.05 * depth;
    label.text = std::to_string(t.id);
    out.markers.push_back(label);
  }
}

}  // namespace egotrack_ros
