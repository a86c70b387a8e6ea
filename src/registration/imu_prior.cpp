#include "egotrack/registration/imu_prior.hpp"

namespace egotrack {

std::optional<RelativeMotion> imu_motion(const std::vector<ImuSample>& samples, int prev, int cur) {
  if (cur <= prev) return std::nullopt;
  // Samples are sorted and consecutive (read_imu_csv checks), so frame k sits at a fixed offset.
  if (samples.empty()) return std::nullopt;
  const int first = samples.front().frame;
  RelativeMotion m;
  for (int k = prev + 1; k <= cur; ++k) {
    const long i = static_cast<long>(k) - first;
    if (i < 0 || i >= static_cast<long>(samples.size()) || samples[static_cast<std::size_t>(i)].frame != k) {
      return std::nullopt;
    }
    const auto& s = samples[static_cast<std::size_t>(i)];
    const cv::Matx33d R = quaternion_to_matrix(s.q_cur_prev);
    // X_k = R X_{k-1} + t and X_{k-1} = m.R X_prev + m.t  =>  X_k = (R m.R) X_prev + (R m.t + t).
    m.t_cur_prev = R * m.t_cur_prev + s.t_cur_prev;
    m.R_cur_prev = R * m.R_cur_prev;
  }
  return m;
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
