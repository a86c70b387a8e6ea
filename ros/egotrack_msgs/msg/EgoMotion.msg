# The camera's ego-motion from the previous processed image to this one (header = this image's).
Header header
# When the previous processed image was taken.
time previous_stamp
# Whether the warp is trustworthy; when false the tracker treated the motion as unknown.
bool ok
# The warp model fitted ("homography", "affine", ...), as egotrack's ego.model names it.
string model
# 3x3 row-major: maps a pixel of the previous image to its place in this one (x' = H x).
float64[9] homography
int32 inliers
# Residual of the inliers, pixels.
float64 rms
# Images received since the node started that were replaced before they could be processed.
uint32 dropped
