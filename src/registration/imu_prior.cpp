#include "egotrack/registration/imu_prior.hpp"

#include <algorithm>
#include <limits>

#include "egotrack/registration/epipolar.hpp"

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

std::optional<cv::Vec3d> translation_given_rotation(const cv::Matx33d& K, const cv::Matx33d& R_cur_prev,
                                                    std::span<const cv::Point2f> prev, std::span<const cv::Point2f> cur,
                                                    double threshold, int iterations) {
  const std::size_t n = std::min(prev.size(), cur.size());
  if (n < 2) return std::nullopt;
  // Row i of the linear system t . a_i = 0: a_i = (R K^-1 x_prev) x (K^-1 x_cur).
  const cv::Matx33d Kinv = K.inv();
  std::vector<cv::Vec3d> rows(n);
  for (std::size_t i = 0; i < n; ++i) {
    const cv::Vec3d p = R_cur_prev * (Kinv * cv::Vec3d(prev[i].x, prev[i].y, 1.0));
    const cv::Vec3d c = Kinv * cv::Vec3d(cur[i].x, cur[i].y, 1.0);
    rows[i] = p.cross(c);
  }
  auto inliers_of = [&](const cv::Vec3d& t, std::vector<std::size_t>* out) {
    const cv::Matx33d F = fundamental_from_motion(K, RelativeMotion{R_cur_prev, t});
    int count = 0;
    for (std::size_t i = 0; i < n; ++i) {
      if (epipolar_distance(F, prev[i], cur[i]) >= threshold) continue;
      ++count;
      if (out) out->push_back(i);
    }
    return count;
  };
  cv::RNG rng(0x5eedu);  // fixed: the same matches give the same prior
  cv::Vec3d best;
  int best_count = -1;
  for (int it = 0; it < iterations; ++it) {
    const auto i = static_cast<std::size_t>(rng.uniform(0, static_cast<int>(n)));
    const auto j = static_cast<std::size_t>(rng.uniform(0, static_cast<int>(n)));
    const cv::Vec3d t = rows[i].cross(rows[j]);
    const double norm = cv::norm(t);
    if (i == j || norm < 1e-12) continue;
    const int count = inliers_of(t / norm, nullptr);
    if (count > best_count) {
      best_count = count;
      best = t / norm;
    }
  }
  if (best_count < 2) return std::nullopt;
  // Least squares on the inliers: the eigenvector of sum a a^T with the smallest eigenvalue.
  std::vector<std::size_t> inliers;
  inliers_of(best, &inliers);
  cv::Matx33d M = cv::Matx33d::zeros();
  for (const std::size_t i : inliers) M += rows[i] * rows[i].t();
  cv::Mat values, vectors;
  cv::eigen(cv::Mat(M), values, vectors);  // descending eigenvalues
  const cv::Vec3d refined(vectors.at<double>(2, 0), vectors.at<double>(2, 1), vectors.at<double>(2, 2));
  return inliers_of(refined, nullptr) >= best_count ? refined : best;
}

bool GyroIntegrator::add(const GyroSample& sample) {
  if (!samples_.empty() && sample.time < samples_.back().time) return false;
  samples_.push_back(sample);
  return true;
}

std::optional<cv::Matx33d> GyroIntegrator::rotation_to(double frame_time, double max_gap) {
  const std::optional<double> start = std::exchange(last_frame_, frame_time);
  // Keep only the reading in force at frame_time and those after it, for the next interval.
  auto prune = [&] {
    auto it = std::upper_bound(samples_.begin(), samples_.end(), frame_time,
                               [](double t, const GyroSample& s) { return t < s.time; });
    if (it != samples_.begin()) --it;
    samples_.erase(samples_.begin(), it);
  };
  if (!start || frame_time <= *start || samples_.empty()) {
    prune();
    return std::nullopt;
  }
  const double t0 = *start, t1 = frame_time;
  // Body rotation over [t0, t1] as the product of exp([w]x dt) (R_world_body(t1) =
  // R_world_body(t0) * delta); the points' rotation from t0's axes to t1's is delta^T.
  cv::Matx33d delta = cv::Matx33d::eye();
  // Each reading holds until the next one; a stretch longer than max_gap without a reading
  // (before the first, between two, after the last) means the interval is not covered.
  bool covered = samples_.front().time - t0 <= max_gap;
  for (std::size_t i = 0; i < samples_.size(); ++i) {
    const double next = i + 1 < samples_.size() ? samples_[i + 1].time : std::numeric_limits<double>::infinity();
    const double a = i == 0 ? t0 : std::max(samples_[i].time, t0);
    const double b = std::min(next, t1);
    if (b <= a) continue;
    if (b - std::max(samples_[i].time, t0) > max_gap) covered = false;
    delta = delta * rotation_from_vector(samples_[i].omega * (b - a));
  }
  prune();
  if (!covered) return std::nullopt;
  return R_ci_ * delta.t() * R_ci_.t();
}

void GyroIntegrator::reset() {
  samples_.clear();
  last_frame_.reset();
}

}  // namespace egotrack
