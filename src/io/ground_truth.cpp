#include "egotrack/io/ground_truth.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <optional>

#include <fmt/format.h>
#include <opencv2/imgcodecs.hpp>

#include "egotrack/core/error.hpp"
#include "io/csv.hpp"
#include "io/image_file.hpp"

namespace egotrack {

std::vector<CameraPose> read_camera_gt_csv(const std::filesystem::path& path) {
  std::ifstream in(path);
  if (!in) throw InputError(fmt::format("{}: cannot open the camera poses", path.string()));
  std::vector<CameraPose> poses;
  csv::for_each_line(in, path, [&](std::string_view line, int number) {
    if (line.empty() || (number == 1 && line.rfind("frame", 0) == 0)) return;
    const auto f = csv::split(line);
    const auto bad = [] { return csv::LineError{"expected frame,cx,cy,cz,qw,qx,qy,qz"}; };
    if (f.size() != 8) throw bad();
    double v[8];
    for (std::size_t i = 0; i < 8; ++i) {
      const auto number_i = csv::parse_number(f[i]);
      if (!number_i) throw bad();
      v[i] = *number_i;
    }
    if (v[0] != std::floor(v[0]) || std::abs(v[0]) > 2e9) throw bad();
    CameraPose p;
    p.frame = static_cast<int>(v[0]);
    p.centre = {v[1], v[2], v[3]};
    const cv::Vec4d q(v[4], v[5], v[6], v[7]);
    if (std::abs(cv::norm(q) - 1.0) > 1e-3) throw csv::LineError{"the quaternion is not a unit quaternion"};
    p.R_world_cam = quaternion_to_matrix(q);
    poses.push_back(p);
  });
  if (poses.empty()) throw InputError(fmt::format("{}: no camera poses", path.string()));
  return poses;
}

void write_camera_gt_csv(const std::vector<CameraPose>& poses, const std::filesystem::path& path) {
  csv::write_text(path, "the camera poses", [&](std::ostream& out) {
    out << "frame,cx,cy,cz,qw,qx,qy,qz\n";
    for (const auto& p : poses) {
      const cv::Vec4d q = matrix_to_quaternion(p.R_world_cam);
      out << fmt::format("{},{:.9g},{:.9g},{:.9g},{:.12g},{:.12g},{:.12g},{:.12g}\n", p.frame, p.centre[0],
                         p.centre[1], p.centre[2], q[0], q[1], q[2], q[3]);
    }
  });
}

void write_disparity_png(const cv::Mat& disparity, const std::filesystem::path& path) {
  if (disparity.type() != CV_32F) throw InputError(fmt::format("{}: disparity must be CV_32F", path.string()));
  cv::Mat out(disparity.size(), CV_16U);
  for (int y = 0; y < disparity.rows; ++y) {
    const float* d = disparity.ptr<float>(y);
    ushort* o = out.ptr<ushort>(y);
    for (int x = 0; x < disparity.cols; ++x) {
      const double v = d[x] > 0 ? std::round(static_cast<double>(d[x]) * 256.0) : 0.0;
      o[x] = static_cast<ushort>(std::clamp(v, 0.0, 65535.0));
    }
  }
  if (!try_imwrite(path, out)) throw InputError(fmt::format("{}: cannot write the disparity image", path.string()));
}

cv::Mat read_disparity_png(const std::filesystem::path& path) {
  const cv::Mat raw = cv::imread(path.string(), cv::IMREAD_ANYDEPTH | cv::IMREAD_GRAYSCALE);
  if (raw.empty()) throw InputError(fmt::format("{}: cannot read the disparity image", path.string()));
  if (raw.type() != CV_16U) throw InputError(fmt::format("{}: a disparity image must be 16-bit single-channel", path.string()));
  cv::Mat d;
  raw.convertTo(d, CV_32F, 1.0 / 256.0);
  return d;
}

}  // namespace egotrack
