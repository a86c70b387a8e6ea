#include "egotrack/video/video_writer.hpp"

#include <stdexcept>
#include <system_error>
#include <utility>
#include <vector>

#include <fmt/format.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>

#include "egotrack/core/error.hpp"
#include "io/image_file.hpp"

namespace egotrack {
namespace {

namespace fs = std::filesystem;

// "<stem>.part<ext>": the extension stays last so FFmpeg guesses the right container.
fs::path part_name(const fs::path& p) {
  return p.parent_path() / (p.stem().string() + ".part" + p.extension().string());
}

bool try_open(cv::VideoWriter& w, const fs::path& file, int api, const char* fourcc, double fps, cv::Size size) {
  std::error_code ec;
  fs::remove(file, ec);  // a part file left by a killed run
  const int code = cv::VideoWriter::fourcc(fourcc[0], fourcc[1], fourcc[2], fourcc[3]);
  try {
    w.open(file.string(), api, code, fps, size, true);
  } catch (const cv::Exception&) {
    return false;  // a backend that throws instead of returning false: treat as "cannot open"
  }
  return w.isOpened();
}

}  // namespace

VideoSink::VideoSink(std::filesystem::path path, cv::Size frame_size, double fps) : size_(frame_size) {
  if (frame_size.width <= 0 || frame_size.height <= 0) {
    throw std::invalid_argument(fmt::format("VideoSink: empty frame size for {}", path.string()));
  }
  if (!(fps > 0.0)) throw std::invalid_argument(fmt::format("VideoSink: fps ({}) must be positive for {}", fps, path.string()));
  if (path.filename().empty()) throw InputError(fmt::format("{}: not a file name for a video", path.string()));
  if (!path.parent_path().empty()) {
    std::error_code ec;
    fs::create_directories(path.parent_path(), ec);
    if (ec) throw InputError(fmt::format("{}: cannot create folder: {}", path.parent_path().string(), ec.message()));
  }

  const bool want_avi = path.extension() == ".avi" || path.extension() == ".AVI";
  if (!want_avi && try_open(writer_, part_name(path), cv::CAP_FFMPEG, "avc1", fps, size_)) {
    path_ = path;
    codec_ = "avc1";
  } else {
    fs::path avi = path;
    avi.replace_extension(".avi");
    if (!try_open(writer_, part_name(avi), cv::CAP_OPENCV_MJPEG, "MJPG", fps, size_)) {
      throw InputError(fmt::format("{}: cannot open a video writer (tried {}MJPG {})", path.string(),
                                   want_avi ? "" : "H.264 .mp4 and ", avi.string()));
    }
    fell_back_ = !want_avi;
    path_ = avi;
    codec_ = "MJPG";
  }
  part_ = part_name(path_);
  open_ = true;
}

VideoSink::~VideoSink() {
  if (!open_) return;
  open_ = false;
  try {
    if (!finished_) writer_.release();  // a playable part file: the container index is written on release
    if (frames_ == 0) {
      std::error_code ec;
      fs::remove(part_, ec);
    }
  } catch (...) {
    // A destructor must not throw; whatever was written stays in the part file.
  }
}

void VideoSink::write(const cv::Mat& bgr) {
  if (!open_) throw std::logic_error(fmt::format("VideoSink: write after close of {}", path_.string()));
  if (bgr.type() != CV_8UC3 || bgr.size() != size_) {
    throw std::invalid_argument(fmt::format("VideoSink {}: frame {}x{} type {}, expected {}x{} CV_8UC3",
                                            path_.string(), bgr.cols, bgr.rows, bgr.type(), size_.width, size_.height));
  }
  writer_.write(bgr);
  ++frames_;
}

void VideoSink::finish() {
  if (!open_ || finished_) return;
  finished_ = true;
  writer_.release();  // flushes the encoder and writes the container index
  if (frames_ == 0) return;
  // cv::VideoWriter reports no write error: read the file back. A full disk typically leaves
  // an MP4 without its moov atom, which does not open at all.
  std::error_code ec;
  const auto bytes = fs::file_size(part_, ec);
  bool readable = !ec && bytes > 0;
  if (readable) {
    cv::VideoCapture check(part_.string());
    cv::Mat first;
    readable = check.isOpened() && check.read(first) && !first.empty();
  }
  if (!readable) {
    throw InputError(fmt::format("{}: the video is incomplete ({} frames written, the file does not play back; disk "
                                 "full?); kept as {}",
                                 path_.string(), frames_, part_.string()));
  }
}

void VideoSink::close() {
  if (!open_) return;
  finish();
  open_ = false;
  std::error_code ec;
  if (frames_ == 0) {
    fs::remove(part_, ec);
    return;
  }
  fs::rename(part_, path_, ec);
  if (ec) throw InputError(fmt::format("{}: cannot rename {} onto it: {}", path_.string(), part_.string(), ec.message()));
}

PngSink::PngSink(std::filesystem::path dir, int first_number, int compression)
    : dir_(std::move(dir)), next_(first_number), compression_(compression) {
  if (compression < 0 || compression > 9) throw std::invalid_argument(fmt::format("PngSink: compression ({}) must lie in [0, 9]", compression));
  std::error_code ec;
  fs::create_directories(dir_, ec);
  if (ec || !fs::is_directory(dir_)) {
    throw InputError(fmt::format("{}: cannot create the frames folder{}{}", dir_.string(), ec ? ": " : "",
                                 ec ? ec.message() : std::string()));
  }
}

std::filesystem::path PngSink::next_path() const { return dir_ / fmt::format("frame_{:06d}.png", next_); }

void PngSink::write(const cv::Mat& bgr) {
  if (closed_) throw std::logic_error(fmt::format("PngSink: write after close of {}", dir_.string()));
  if (bgr.empty() || bgr.depth() != CV_8U || (bgr.channels() != 1 && bgr.channels() != 3)) {
    throw std::invalid_argument(fmt::format("PngSink {}: frame must be CV_8UC1 or CV_8UC3", dir_.string()));
  }
  const fs::path final_path = next_path();
  const fs::path part = dir_ / fmt::format("frame_{:06d}.part.png", next_);
  const std::vector<int> params{cv::IMWRITE_PNG_COMPRESSION, compression_};
  const bool ok = try_imwrite(part, bgr, params);
  std::error_code ec;
  if (ok) fs::rename(part, final_path, ec);
  if (!ok || ec) {
    fs::remove(part, ec);
    throw InputError(fmt::format("{}: cannot write the frame", final_path.string()));
  }
  ++next_;
  ++frames_;
}

}  // namespace egotrack
