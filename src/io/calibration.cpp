#include "egotrack/io/calibration.hpp"

#include <cmath>
#include <string>
#include <string_view>
#include <system_error>

#include <fmt/format.h>

#include "egotrack/core/error.hpp"
#include "core/format.hpp"

namespace egotrack {
namespace {

// Writes a FileStorage file through body(fs) under a temporary name, then renames it to `path`.
// The temporary keeps the extension: FileStorage picks the format (YAML, XML, JSON) from it.
template <class Body>
void write_storage(const std::filesystem::path& path, std::string_view what, Body&& body) {
  const auto tmp = path.parent_path() / (".tmp-" + path.filename().string());
  {
    cv::FileStorage fs(tmp.string(), cv::FileStorage::WRITE);
    if (!fs.isOpened()) throw InputError(fmt::format("{}: cannot write {}", path.string(), what));
    body(fs);
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) throw InputError(fmt::format("{}: cannot write {}: {}", path.string(), what, ec.message()));
}

// The matrix under `key`, its declared size checked before OpenCV allocates it: a file that
// declared a 3 x 10^9 matrix made FileStorage ask for 48 GB (found by fuzz_sensors).
cv::Mat read_3x3(const cv::FileNode& node, const std::string& file, const std::string& key) {
  if (node.isMap()) {
    const cv::FileNode rows = node["rows"], cols = node["cols"];
    if (!rows.isInt() || !cols.isInt()) {
      throw InputError(fmt::format("{}: key '{}' does not give its rows and cols as numbers", file, key));
    }
    if (static_cast<int>(rows) != 3 || static_cast<int>(cols) != 3) {
      throw InputError(fmt::format("{}: key '{}' is a {}x{} matrix, expected 3x3", file, key, static_cast<int>(rows),
                                   static_cast<int>(cols)));
    }
  }
  cv::Mat m;
  node >> m;
  return m;
}

}  // namespace

cv::Matx33d read_intrinsics(const std::filesystem::path& path, cv::Size* image_size) {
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
    K = read_3x3(node, path.string(), fs["K"].empty() ? "camera_matrix" : "K");
    if (image_size != nullptr) {
      int w = 0, h = 0;
      if (fs["width"].isInt()) fs["width"] >> w;
      if (fs["height"].isInt()) fs["height"] >> h;
      if (w < 0 || h < 0) throw InputError(fmt::format("{}: negative image size {}x{}", path.string(), w, h));
      *image_size = w > 0 && h > 0 ? cv::Size(w, h) : cv::Size();
    }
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
  } catch (const InputError&) {
    throw;
  } catch (const std::exception& e) {
    // FileStorage's parser also lets std::length_error out on some malformed files (found by
    // fuzz_sensors).
    throw InputError(fmt::format("{}: the intrinsics file does not parse: {}", path.string(), e.what()));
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
  write_storage(path, "the intrinsics file", [&](cv::FileStorage& fs) {
    fs << "K" << cv::Mat(K);
    fs << "width" << image_size.width << "height" << image_size.height;
  });
}

StereoCalib read_stereo_calib(const std::filesystem::path& path) {
  const std::string name = path.string();
  if (!std::filesystem::is_regular_file(path)) throw InputError(fmt::format("{}: cannot open the stereo calibration", name));
  StereoCalib calib;
  try {
    cv::FileStorage fs(name, cv::FileStorage::READ);
    if (!fs.isOpened()) throw InputError(fmt::format("{}: the stereo calibration does not parse", name));
    const cv::FileNode k = fs["K"];
    if (k.empty()) throw InputError(fmt::format("{}: no key 'K' in the stereo calibration", name));
    cv::Mat K = read_3x3(k, name, "K");
    if (K.rows != 3 || K.cols != 3) throw InputError(fmt::format("{}: 'K' must be a 3x3 matrix", name));
    K.convertTo(K, CV_64F);
    calib.K = cv::Matx33d(K);
    const cv::FileNode b = fs["baseline"];
    if (b.empty() || !(b.isReal() || b.isInt())) {
      throw InputError(fmt::format("{}: no number 'baseline' (metres) in the stereo calibration", name));
    }
    calib.baseline = static_cast<double>(b);
    int w = 0, h = 0;
    if (!fs["width"].empty()) fs["width"] >> w;
    if (!fs["height"].empty()) fs["height"] >> h;
    calib.image_size = cv::Size(w, h);
  } catch (const cv::Exception& e) {
    throw InputError(fmt::format("{}: the stereo calibration does not parse (expected OpenCV YAML, XML or JSON): {}", name,
                                 e.err.empty() ? e.what() : e.err));
  } catch (const InputError&) {
    throw;
  } catch (const std::exception& e) {
    throw InputError(fmt::format("{}: the stereo calibration does not parse: {}", name, e.what()));
  }
  if (!(calib.K(0, 0) > 0) || !(calib.K(1, 1) > 0)) {
    throw InputError(fmt::format("{}: K must have positive focal lengths, got fx {} fy {}", name, calib.K(0, 0), calib.K(1, 1)));
  }
  if (!(calib.baseline > 0) || !std::isfinite(calib.baseline)) {
    throw InputError(fmt::format("{}: baseline must be positive (metres), got {}", name, calib.baseline));
  }
  if (calib.image_size.width < 0 || calib.image_size.height < 0) {
    throw InputError(fmt::format("{}: negative image size {}", name, size_text(calib.image_size)));
  }
  return calib;
}

void write_stereo_calib(const StereoCalib& calib, const std::filesystem::path& path) {
  write_storage(path, "the stereo calibration", [&](cv::FileStorage& fs) {
    fs << "K" << cv::Mat(calib.K);
    fs << "baseline" << calib.baseline;
    fs << "width" << calib.image_size.width << "height" << calib.image_size.height;
  });
}

}  // namespace egotrack
