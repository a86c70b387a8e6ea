#include "egotrack/core/camera.hpp"

#include <algorithm>
#include <cmath>

#include <opencv2/calib3d.hpp>

namespace egotrack {

cv::Matx33d quaternion_to_matrix(const cv::Vec4d& q_in) {
  const double n = cv::norm(q_in);
  const cv::Vec4d q = n > 0 ? q_in * (1.0 / n) : cv::Vec4d(1, 0, 0, 0);
  const double w = q[0], x = q[1], y = q[2], z = q[3];
  return {1 - 2 * (y * y + z * z), 2 * (x * y - w * z),     2 * (x * z + w * y),
          2 * (x * y + w * z),     1 - 2 * (x * x + z * z), 2 * (y * z - w * x),
          2 * (x * z - w * y),     2 * (y * z + w * x),     1 - 2 * (x * x + y * y)};
}

cv::Vec4d matrix_to_quaternion(const cv::Matx33d& R) {
  // Via the rotation vector: robust for every angle, and no branch on the largest diagonal.
  cv::Vec3d rvec;
  cv::Rodrigues(R, rvec);
  const double angle = cv::norm(rvec);
  if (angle < 1e-15) return {1, 0, 0, 0};
  const cv::Vec3d axis = rvec * (1.0 / angle);
  const double s = std::sin(angle / 2);
  cv::Vec4d q(std::cos(angle / 2), axis[0] * s, axis[1] * s, axis[2] * s);
  if (q[0] < 0) q = -q;
  return q;
}

double rotation_angle(const cv::Matx33d& R) {
  const double c = std::clamp((cv::trace(R) - 1.0) / 2.0, -1.0, 1.0);
  return std::acos(c);
}

cv::Matx33d rotation_from_vector(const cv::Vec3d& rvec) {
  cv::Matx33d R;
  cv::Rodrigues(rvec, R);
  return R;
}

cv::Vec3d rotation_vector(const cv::Matx33d& R) {
  cv::Vec3d r;
  cv::Rodrigues(R, r);
  return r;
}

cv::Matx33d fundamental_from_motion(const cv::Matx33d& K, const RelativeMotion& motion) {
  const cv::Vec3d& t = motion.t_cur_prev;
  const cv::Matx33d tx(0, -t[2], t[1], t[2], 0, -t[0], -t[1], t[0], 0);
  const cv::Matx33d Kinv = K.inv();
  cv::Matx33d F = Kinv.t() * tx * motion.R_cur_prev * Kinv;
  const double n = cv::norm(F);
  if (n > 0) F *= 1.0 / n;
  return F;
}

}  // namespace egotrack
