# vision_msgs/Detection2DArray: the confirmed tracks of one image (header = the image's).
Header header
Detection2D[] detections
