#include "egotrack/io/calibration.hpp"

#include <cmath>
#include <fstream>
#include <optional>
#include <sstream>
#include <string>
#include <string_view>
#include <system_error>

#include <fmt/format.h>
#include <yaml-cpp/yaml.h>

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

/// The keys of a calibration file, whatever its format.
struct CalibFile {
  std::optional<cv::Matx33d> K;
  std::string K_key;               ///< "K" or "camera_matrix": the key K was read from.
  std::optional<double> baseline;  ///< Empty when absent or not a number.
  int width = 0, height = 0;       ///< 0 when absent.
};

std::string does_not_parse(const std::string& file, std::string_view what, int line, std::string_view why) {
  return line > 0 ? fmt::format("{}:{}: {} does not parse: {}", file, line, what, why)
                  : fmt::format("{}: {} does not parse: {}", file, what, why);
}

// OpenCV 4.6's FileStorage YAML parser never returns on some malformed files (fuzz_sensors
// found "%YAML:1.\n  s:3\n----\n"), so YAML is read with yaml-cpp, which the configuration
// codec uses too; only XML and JSON (which OpenCV's calibration tools can also write) still go
// through FileStorage.
CalibFile read_yaml(std::string text, const std::string& file, std::string_view what) {
  // OpenCV writes "%YAML:1.0", which is not a YAML directive: the line is blanked, so that
  // yaml-cpp's line numbers stay the file's.
  if (text.rfind("%YAML", 0) == 0) text.erase(0, text.find('\n'));
  CalibFile c;
  int line = 0;
  try {
    const YAML::Node root = YAML::Load(text);
    if (!root.IsMap()) throw InputError(does_not_parse(file, what, 0, "expected keys such as 'K: !!opencv-matrix'"));
    for (const char* key : {"K", "camera_matrix"}) {
      const YAML::Node m = root[key];
      if (!m) continue;
      line = m.Mark().line + 1;
      // An OpenCV matrix: rows, cols, dt, data; the size is checked before anything is read.
      if (!m.IsMap() || !m["rows"] || !m["cols"] || !m["data"] || !m["data"].IsSequence()) {
        throw InputError(fmt::format("{}:{}: key '{}' is not a matrix (rows, cols, data)", file, line, key));
      }
      const int rows = m["rows"].as<int>(), cols = m["cols"].as<int>();
      if (rows != 3 || cols != 3) {
        throw InputError(fmt::format("{}: key '{}' is a {}x{} matrix, expected 3x3", file, key, rows, cols));
      }
      if (m["data"].size() != 9) {
        throw InputError(fmt::format("{}:{}: key '{}' has {} numbers, expected 9", file, line, key, m["data"].size()));
      }
      cv::Matx33d K;
      for (int i = 0; i < 9; ++i) K.val[i] = m["data"][static_cast<std::size_t>(i)].as<double>();
      c.K = K;
      c.K_key = key;
      break;
    }
    if (const YAML::Node b = root["baseline"]; b && b.IsScalar()) {
      double v = 0;
      if (YAML::convert<double>::decode(b, v)) c.baseline = v;
    }
    for (auto [key, out] : {std::pair{"width", &c.width}, std::pair{"height", &c.height}}) {
      if (const YAML::Node n = root[key]) {
        line = n.Mark().line + 1;
        *out = n.as<int>();
      }
    }
  } catch (const YAML::Exception& e) {
    throw InputError(does_not_parse(file, what, e.mark.is_null() ? line : e.mark.line + 1, e.msg));
  }
  return c;
}

CalibFile read_storage(const std::string& file, std::string_view what) {
  CalibFile c;
  try {
    cv::FileStorage fs(file, cv::FileStorage::READ);
    if (!fs.isOpened()) throw InputError(does_not_parse(file, what, 0, "not an OpenCV XML or JSON file"));
    for (const char* key : {"K", "camera_matrix"}) {
      const cv::FileNode node = fs[key];
      if (node.empty()) continue;
      // The declared size is checked before OpenCV allocates the matrix: a file that declared
      // a 3 x 10^9 matrix made FileStorage ask for 48 GB (found by fuzz_sensors).
      if (node.isMap()) {
        const cv::FileNode rows = node["rows"], cols = node["cols"];
        if (!rows.isInt() || !cols.isInt()) {
          throw InputError(fmt::format("{}: key '{}' does not give its rows and cols as numbers", file, key));
        }
        if (static_cast<int>(rows) != 3 || static_cast<int>(cols) != 3) {
          throw InputError(fmt::format("{}: key '{}' is a {}x{} matrix, expected 3x3", file, key,
                                       static_cast<int>(rows), static_cast<int>(cols)));
        }
      }
      cv::Mat m;
      node >> m;
      if (m.rows != 3 || m.cols != 3 || m.channels() != 1) {
        throw InputError(fmt::format("{}: key '{}' is a {}x{} matrix, expected 3x3", file, key, m.rows, m.cols));
      }
      cv::Matx33d K;
      m.convertTo(cv::Mat(3, 3, CV_64F, K.val), CV_64F);
      c.K = K;
      c.K_key = key;
      break;
    }
    if (const cv::FileNode b = fs["baseline"]; b.isReal() || b.isInt()) c.baseline = static_cast<double>(b);
    if (fs["width"].isInt()) fs["width"] >> c.width;
    if (fs["height"].isInt()) fs["height"] >> c.height;
  } catch (const cv::Exception& e) {
    // OpenCV's parsers put "<file>(<line>): <problem>" into e.func; turn it into file:line.
    const std::string& where = e.func;
    const auto close = where.find("): ");
    const auto open = close == std::string::npos ? std::string::npos : where.rfind('(', close);
    if (open != std::string::npos) {
      throw InputError(fmt::format("{}:{}: {} does not parse: {}", file, where.substr(open + 1, close - open - 1), what,
                                   where.substr(close + 3)));
    }
    throw InputError(does_not_parse(file, what, 0, e.err.empty() ? std::string(e.what()) : e.err));
  } catch (const InputError&) {
    throw;
  } catch (const std::exception& e) {
    // FileStorage's parser also lets std::length_error out on some malformed files (found by
    // fuzz_sensors).
    throw InputError(does_not_parse(file, what, 0, e.what()));
  }
  return c;
}

/// Reads a calibration file: YAML with yaml-cpp, XML and JSON with cv::FileStorage (by the
/// first character, as FileStorage itself decides).
CalibFile read_calib_file(const std::filesystem::path& path, std::string_view what) {
  const std::string file = path.string();
  std::ifstream in(path, std::ios::binary);
  if (!std::filesystem::is_regular_file(path) || !in) throw InputError(fmt::format("{}: cannot open {}", file, what));
  std::ostringstream text;
  text << in.rdbuf();
  std::string content = text.str();
  const auto first = content.find_first_not_of(" \t\r\n");
  const char c = first == std::string::npos ? '\0' : content[first];
  return c == '<' || c == '{' ? read_storage(file, what) : read_yaml(std::move(content), file, what);
}

}  // namespace

cv::Matx33d read_intrinsics(const std::filesystem::path& path, cv::Size* image_size) {
  const CalibFile c = read_calib_file(path, "the intrinsics file");
  if (!c.K) {
    throw InputError(fmt::format("{}: no key 'K' (or 'camera_matrix') in the intrinsics file", path.string()));
  }
  if (image_size != nullptr) {
    if (c.width < 0 || c.height < 0) {
      throw InputError(fmt::format("{}: negative image size {}x{}", path.string(), c.width, c.height));
    }
    *image_size = c.width > 0 && c.height > 0 ? cv::Size(c.width, c.height) : cv::Size();
  }
  const cv::Matx33d& Kd = *c.K;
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
  const CalibFile c = read_calib_file(path, "the stereo calibration");
  if (!c.K) throw InputError(fmt::format("{}: no key 'K' in the stereo calibration", name));
  if (!c.baseline) throw InputError(fmt::format("{}: no number 'baseline' (metres) in the stereo calibration", name));
  StereoCalib calib;
  calib.K = *c.K;
  calib.baseline = *c.baseline;
  calib.image_size = cv::Size(c.width, c.height);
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
