# vision_msgs/ObjectHypothesisWithPose (ROS 1 noetic layout).
# id: the class; egotrack has one, 0 = "moves on its own".
int64 id
# score: the track's confidence in [0, 1].
float64 score
# pose: unused (2-D tracks); zero, with covariance 0.
geometry_msgs/PoseWithCovariance pose
