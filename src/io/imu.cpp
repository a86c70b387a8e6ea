#include "egotrack/io/imu.hpp"

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <string>

#include <fmt/format.h>
#include <opencv2/calib3d.hpp>

#include "egotrack/core/error.hpp"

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

namespace {

std::vector<std::string> split_commas(const std::string& line) {
  std::vector<std::string> out;
  std::size_t start = 0;
  while (true) {
    const auto comma = line.find(',', start);
    out.push_back(line.substr(start, comma == std::string::npos ? std::string::npos : comma - start));
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  return out;
}

double parse_number(const std::string& field, const std::filesystem::path& path, int line_no, int column) {
  const char* begin = field.c_str();
  while (*begin == ' ' || *begin == '\t') ++begin;
  char* end = nullptr;
  errno = 0;
  const double v = std::strtod(begin, &end);
  while (end && (*end == ' ' || *end == '\t' || *end == '\r')) ++end;
  if (end == begin || (end && *end != '\0') || errno == ERANGE || !std::isfinite(v)) {
    throw InputError(fmt::format("{}:{}: column {} ('{}') is not a number", path.string(), line_no, column, field));
  }
  return v;
}

}  // namespace

std::vector<ImuSample> read_imu_csv(const std::filesystem::path& path) {
  std::ifstream in(path);
  if (!in) throw InputError(fmt::format("{}: cannot open the IMU log", path.string()));
  std::vector<ImuSample> samples;
  std::string line;
  int line_no = 0;
  bool header_seen = false;
  constexpr int kColumns = 8;
  while (std::getline(in, line)) {
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.find_first_not_of(" \t") == std::string::npos) continue;
    if (!header_seen) {
      header_seen = true;
      // The header is the first non-empty line when it does not start with a number.
      const auto first = line.find_first_not_of(" \t");
      if (!(std::isdigit(static_cast<unsigned char>(line[first])) || line[first] == '-' || line[first] == '+')) {
        const auto names = split_commas(line);
        if (static_cast<int>(names.size()) != kColumns) {
          throw InputError(fmt::format("{}:{}: header has {} columns, expected {} (frame,qw,qx,qy,qz,tx,ty,tz)",
                                       path.string(), line_no, names.size(), kColumns));
        }
        continue;
      }
    }
    const auto fields = split_commas(line);
    if (static_cast<int>(fields.size()) != kColumns) {
      throw InputError(fmt::format("{}:{}: {} columns, expected {} (frame,qw,qx,qy,qz,tx,ty,tz)", path.string(),
                                   line_no, fields.size(), kColumns));
    }
    double v[kColumns];
    for (int c = 0; c < kColumns; ++c) v[c] = parse_number(fields[static_cast<std::size_t>(c)], path, line_no, c + 1);
    if (v[0] != std::floor(v[0]) || v[0] < 1 || v[0] > 1e9) {
      throw InputError(fmt::format("{}:{}: frame '{}' is not a positive integer", path.string(), line_no, fields[0]));
    }
    ImuSample s;
    s.frame = static_cast<int>(v[0]);
    s.q_cur_prev = {v[1], v[2], v[3], v[4]};
    s.t_cur_prev = {v[5], v[6], v[7]};
    const double qn = cv::norm(s.q_cur_prev);
    if (std::abs(qn - 1.0) > 1e-3) {
      throw InputError(fmt::format("{}:{}: quaternion norm {:.6f} is not 1", path.string(), line_no, qn));
    }
    s.q_cur_prev *= 1.0 / qn;
    if (!samples.empty()) {
      const int expected = samples.back().frame + 1;
      if (s.frame < expected) {
        throw InputError(fmt::format("{}:{}: frame {} does not increase (previous row is frame {})", path.string(),
                                     line_no, s.frame, samples.back().frame));
      }
      if (s.frame > expected) {
        throw InputError(fmt::format("{}:{}: frame {} follows frame {}: missing frame{} {}", path.string(), line_no,
                                     s.frame, samples.back().frame, s.frame - expected > 1 ? "s" : "",
                                     s.frame - expected > 1 ? fmt::format("{}-{}", expected, s.frame - 1)
                                                            : std::to_string(expected)));
      }
    }
    samples.push_back(s);
  }
  if (samples.empty()) throw InputError(fmt::format("{}: the IMU log has no samples", path.string()));
  return samples;
}

void write_imu_csv(const std::vector<ImuSample>& samples, const std::filesystem::path& path) {
  auto tmp = path;
  tmp += ".tmp";
  {
    std::ofstream out(tmp);
    if (!out) throw InputError(fmt::format("{}: cannot write the IMU log", path.string()));
    out << "frame,qw,qx,qy,qz,tx,ty,tz\n";
    for (const auto& s : samples) {
      out << fmt::format("{},{:.12g},{:.12g},{:.12g},{:.12g},{:.12g},{:.12g},{:.12g}\n", s.frame, s.q_cur_prev[0],
                         s.q_cur_prev[1], s.q_cur_prev[2], s.q_cur_prev[3], s.t_cur_prev[0], s.t_cur_prev[1],
                         s.t_cur_prev[2]);
    }
    if (!out) throw InputError(fmt::format("{}: writing the IMU log failed", path.string()));
  }
  std::filesystem::rename(tmp, path);
}

cv::Matx33d read_intrinsics(const std::filesystem::path& path) {
  if (!std::filesystem::is_regular_file(path)) {
    throw InputError(fmt::format("{}: cannot open the intrinsics file", path.string()));
  }
  cv::Mat K;
  try {
    cv::FileStorage fs(path.string(), cv::FileStorage::READ);
    if (!fs.isOpened()) throw InputError(fmt::format("{}: the intrinsics file does not parse", path.string()));
    cv::FileNode node = fs["K"];
    if (node.empty()) node = fs["camera_matrix"];
    if (node.empty()) {
      throw InputError(fmt::format("{}: no key 'K' (or 'camera_matrix') in the intrinsics file", path.string()));
    }
    node >> K;
  } catch (const cv::Exception& e) {
    // OpenCV's parsers put "<file>(<line>): <problem>" into e.func; turn it into file:line.
    const std::string& where = e.func;
    const auto close = where.find("): ");
    const auto open = close == std::string::npos ? std::string::npos : where.rfind('(', close);
    if (open != std::string::npos) {
      throw InputError(fmt::format("{}:{}: the intrinsics file does not parse: {}", path.string(),
                                   where.substr(open + 1, close - open - 1), where.substr(close + 3)));
    }
    throw InputError(fmt::format("{}: the intrinsics file does not parse (expected OpenCV YAML, XML or JSON): {}",
                                 path.string(), e.err));
  }
  if (K.rows != 3 || K.cols != 3 || K.channels() != 1) {
    throw InputError(fmt::format("{}: key 'K' is a {}x{} matrix, expected 3x3", path.string(), K.rows, K.cols));
  }
  cv::Matx33d Kd;
  K.convertTo(cv::Mat(3, 3, CV_64F, Kd.val), CV_64F);
  if (!(Kd(0, 0) > 0 && Kd(1, 1) > 0) || Kd(1, 0) != 0 || Kd(2, 0) != 0 || Kd(2, 1) != 0 || Kd(2, 2) != 1) {
    throw InputError(fmt::format("{}: K is not a camera matrix [fx s cx; 0 fy cy; 0 0 1] with fx, fy > 0",
                                 path.string()));
  }
  return Kd;
}

void write_intrinsics(const cv::Matx33d& K, cv::Size image_size, const std::filesystem::path& path) {
  // FileStorage picks the format from the extension, so the temporary keeps it.
  auto tmp = path.parent_path() / (".tmp-" + path.filename().string());
  {
    cv::FileStorage fs(tmp.string(), cv::FileStorage::WRITE);
    if (!fs.isOpened()) throw InputError(fmt::format("{}: cannot write the intrinsics file", path.string()));
    fs << "K" << cv::Mat(K);
    fs << "width" << image_size.width << "height" << image_size.height;
  }
  std::filesystem::rename(tmp, path);
}

}  // namespace egotrack
