#include "egotrack/io/imu_log.hpp"

#include <cctype>
#include <cmath>
#include <string>

#include <fmt/format.h>

#include "egotrack/core/error.hpp"
#include "io/csv.hpp"

namespace egotrack {

std::vector<ImuSample> read_imu_csv(const std::filesystem::path& path) {
  using csv::LineError;
  std::ifstream in(path);
  if (!in) throw InputError(fmt::format("{}: cannot open the IMU log", path.string()));
  std::vector<ImuSample> samples;
  bool header_seen = false;
  constexpr int kColumns = 8;
  csv::for_each_line(in, path, [&](std::string_view line, int) {
    if (line.empty()) return;
    const auto fields = csv::split(line);
    if (!header_seen) {
      header_seen = true;
      // The header is the first non-empty line when it does not start with a number.
      if (!(std::isdigit(static_cast<unsigned char>(line.front())) || line.front() == '-' || line.front() == '+')) {
        if (static_cast<int>(fields.size()) != kColumns) {
          throw LineError{fmt::format("header has {} columns, expected {} (frame,qw,qx,qy,qz,tx,ty,tz)",
                                      fields.size(), kColumns)};
        }
        return;
      }
    }
    if (static_cast<int>(fields.size()) != kColumns) {
      throw LineError{fmt::format("{} columns, expected {} (frame,qw,qx,qy,qz,tx,ty,tz)", fields.size(), kColumns)};
    }
    double v[kColumns];
    for (int c = 0; c < kColumns; ++c) {
      const std::string_view field = fields[static_cast<std::size_t>(c)];
      const auto number = csv::parse_number(field);
      if (!number) throw LineError{fmt::format("column {} ('{}') is not a number", c + 1, field)};
      v[c] = *number;
    }
    if (v[0] != std::floor(v[0]) || v[0] < 1 || v[0] > 1e9) {
      throw LineError{fmt::format("frame '{}' is not a positive integer", fields[0])};
    }
    ImuSample s;
    s.frame = static_cast<int>(v[0]);
    s.q_cur_prev = {v[1], v[2], v[3], v[4]};
    s.t_cur_prev = {v[5], v[6], v[7]};
    const double qn = cv::norm(s.q_cur_prev);
    if (std::abs(qn - 1.0) > 1e-3) throw LineError{fmt::format("quaternion norm {:.6f} is not 1", qn)};
    s.q_cur_prev *= 1.0 / qn;
    if (!samples.empty()) {
      const int expected = samples.back().frame + 1;
      if (s.frame < expected) {
        throw LineError{fmt::format("frame {} does not increase (previous row is frame {})", s.frame,
                                    samples.back().frame)};
      }
      if (s.frame > expected) {
        throw LineError{fmt::format("frame {} follows frame {}: missing frame{} {}", s.frame, samples.back().frame,
                                    s.frame - expected > 1 ? "s" : "",
                                    s.frame - expected > 1 ? fmt::format("{}-{}", expected, s.frame - 1)
                                                           : std::to_string(expected))};
      }
    }
    samples.push_back(s);
  });
  if (samples.empty()) throw InputError(fmt::format("{}: the IMU log has no samples", path.string()));
  return samples;
}

void write_imu_csv(const std::vector<ImuSample>& samples, const std::filesystem::path& path) {
  csv::write_text(path, "the IMU log", [&](std::ostream& out) {
    out << "frame,qw,qx,qy,qz,tx,ty,tz\n";
    for (const auto& s : samples) {
      out << fmt::format("{},{:.12g},{:.12g},{:.12g},{:.12g},{:.12g},{:.12g},{:.12g}\n", s.frame, s.q_cur_prev[0],
                         s.q_cur_prev[1], s.q_cur_prev[2], s.q_cur_prev[3], s.t_cur_prev[0], s.t_cur_prev[1],
                         s.t_cur_prev[2]);
    }
  });
}

}  // namespace egotrack
