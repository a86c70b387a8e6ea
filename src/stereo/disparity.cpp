#include "egotrack/stereo/disparity.hpp"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>

#include "egotrack/core/error.hpp"

namespace egotrack {
namespace {

std::string size_text(cv::Size s) { return fmt::format("{}x{}", s.width, s.height); }

}  // namespace

StereoCalib read_stereo_calib(const std::filesystem::path& path) {
  const std::string name = path.string();
  if (!std::filesystem::is_regular_file(path)) throw InputError(fmt::format("{}: cannot open the stereo calibration", name));
  StereoCalib calib;
  try {
    cv::FileStorage fs(name, cv::FileStorage::READ);
    if (!fs.isOpened()) throw InputError(fmt::format("{}: the stereo calibration does not parse", name));
    const cv::FileNode k = fs["K"];
    if (k.empty()) throw InputError(fmt::format("{}: no key 'K' in the stereo calibration", name));
    cv::Mat K;
    k >> K;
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
  // FileStorage picks the format from the extension, so the temporary keeps it.
  const auto tmp = path.parent_path() / (".tmp-" + path.filename().string());
  {
    cv::FileStorage fs(tmp.string(), cv::FileStorage::WRITE);
    if (!fs.isOpened()) throw InputError(fmt::format("{}: cannot write the stereo calibration", path.string()));
    fs << "K" << cv::Mat(calib.K);
    fs << "baseline" << calib.baseline;
    fs << "width" << calib.image_size.width << "height" << calib.image_size.height;
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) throw InputError(fmt::format("{}: cannot write the stereo calibration: {}", path.string(), ec.message()));
}

struct DisparityEstimator::Impl {
  StereoConfig config;
  cv::Ptr<cv::StereoSGBM> sgbm;
  int levels = 16;
  cv::Mat padded_left, padded_right;
  cv::Mat raw;        // CV_16S, disparity x 16
  cv::Mat disparity;  // CV_32F, pixels

  explicit Impl(const StereoConfig& c) : config((validate(c), c)) {
    const int b = config.block_size;
    levels = (config.num_disparities + 15) / 16 * 16;
    sgbm = cv::StereoSGBM::create(0, levels, b, 8 * b * b, 32 * b * b, config.disp12_max_diff,
                                  0, config.uniqueness, config.speckle_window, config.speckle_range,
                                  config.three_way ? cv::StereoSGBM::MODE_SGBM_3WAY : cv::StereoSGBM::MODE_SGBM);
  }

  const cv::Mat& compute(const cv::Mat& left, const cv::Mat& right) {
    if (left.type() != CV_8UC1 || right.type() != CV_8UC1) {
      throw InputError("disparity: left and right images must be 8-bit grey");
    }
    if (left.size() != right.size()) {
      throw InputError(fmt::format("disparity: left image {} and right image {} differ in size", size_text(left.size()),
                                   size_text(right.size())));
    }
    // SGBM leaves the first num_disparities columns unmatched. Padding both images on the left
    // (edge pixels repeated) lets those columns match wherever the true disparity is at most
    // the column (the match then lies inside the right image); the rest stays unmatched or
    // fails the uniqueness test.
    cv::copyMakeBorder(left, padded_left, 0, 0, levels, 0, cv::BORDER_REPLICATE);
    cv::copyMakeBorder(right, padded_right, 0, 0, levels, 0, cv::BORDER_REPLICATE);
    sgbm->compute(padded_left, padded_right, raw);
    disparity.create(left.size(), CV_32F);
    const float min_d = static_cast<float>(config.min_disparity);
    for (int y = 0; y < disparity.rows; ++y) {
      const short* s = raw.ptr<short>(y) + levels;
      float* d = disparity.ptr<float>(y);
      for (int x = 0; x < disparity.cols; ++x) {
        const float v = static_cast<float>(s[x]) * (1.0f / 16.0f);
        // A match beyond the right image's left edge (x - d < 0) is a match with padding.
        d[x] = (v >= min_d && v > 0.0f && v <= static_cast<float>(x)) ? v : 0.0f;
      }
    }
    return disparity;
  }
};

DisparityEstimator::DisparityEstimator(const StereoConfig& config) : impl_(std::make_unique<Impl>(config)) {}
DisparityEstimator::~DisparityEstimator() = default;
DisparityEstimator::DisparityEstimator(DisparityEstimator&&) noexcept = default;
DisparityEstimator& DisparityEstimator::operator=(DisparityEstimator&&) noexcept = default;
const cv::Mat& DisparityEstimator::compute(const cv::Mat& left, const cv::Mat& right) { return impl_->compute(left, right); }

DisparityError disparity_error(const cv::Mat& estimate, const cv::Mat& truth, const cv::Mat& mask) {
  if (estimate.type() != CV_32F || truth.type() != CV_32F || estimate.size() != truth.size()) {
    throw InputError("disparity_error: estimate and truth must be CV_32F maps of one size");
  }
  if (!mask.empty() && (mask.type() != CV_8U || mask.size() != truth.size())) {
    throw InputError("disparity_error: mask must be CV_8U of the maps' size");
  }
  DisparityError e;
  double sum = 0.0;
  long long bad = 0, truth_valid = 0;
  for (int y = 0; y < truth.rows; ++y) {
    const float* d = estimate.ptr<float>(y);
    const float* g = truth.ptr<float>(y);
    const uchar* m = mask.empty() ? nullptr : mask.ptr<uchar>(y);
    for (int x = 0; x < truth.cols; ++x) {
      if ((m && !m[x]) || !(g[x] > 0)) continue;
      ++truth_valid;
      if (!(d[x] > 0)) continue;
      const double err = std::abs(static_cast<double>(d[x]) - g[x]);
      sum += err;
      bad += err > 1.0;
      ++e.pixels;
    }
  }
  if (e.pixels > 0) {
    e.mean_abs = sum / e.pixels;
    e.bad1 = static_cast<double>(bad) / e.pixels;
  }
  if (truth_valid > 0) e.density = static_cast<double>(e.pixels) / static_cast<double>(truth_valid);
  return e;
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
  bool ok = false;
  try {
    ok = cv::imwrite(path.string(), out);
  } catch (const cv::Exception&) {
    ok = false;
  }
  if (!ok) throw InputError(fmt::format("{}: cannot write the disparity image", path.string()));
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
