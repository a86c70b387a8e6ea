# vision_msgs/Detection2D (ROS 1 noetic layout, without source_img): one confirmed track.
Header header
ObjectHypothesisWithPose[] results
BoundingBox2D bbox
# Always true: every detection egotrack publishes is a confirmed track.
bool is_tracking
# The track's id as decimal text ("7"); stable while the track lives.
string tracking_id
