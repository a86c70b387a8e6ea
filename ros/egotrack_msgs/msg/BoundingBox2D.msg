# vision_msgs/BoundingBox2D: an axis-aligned box in image pixels.
# center.x, center.y: the box centre; center.theta is always 0.
geometry_msgs/Pose2D center
float64 size_x
float64 size_y
