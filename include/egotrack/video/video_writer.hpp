#pragma once
/// @file video_writer.hpp
/// Where rendered frames go: a video file (H.264 .mp4, falling back to MJPG .avi) or a folder of
/// numbered PNGs. Both write under a temporary name and rename when complete, so a final name
/// always denotes a finished file (the same rule as io/atomic_file.hpp's AtomicFile). A VideoSink
/// destroyed without close() (an exception unwinding the run) still finishes the container, so the
/// part file it leaves is a playable video of every frame written.

#include <filesystem>
#include <string>
#include <string_view>

#include <opencv2/core.hpp>
#include <opencv2/videoio.hpp>

namespace egotrack {

/// A destination for rendered BGR frames.
class FrameSink {
 public:
  virtual ~FrameSink() = default;
  /// Appends one frame. Precondition: CV_8UC3 of the sink's size (VideoSink) or any size
  /// (PngSink); std::invalid_argument otherwise.
  virtual void write(const cv::Mat& bgr) = 0;
  /// Finishes the output (idempotent). Further writes throw std::logic_error.
  virtual void close() = 0;
  [[nodiscard]] virtual int frames_written() const = 0;
};

/// A video file. `path` with extension .avi asks for MJPG directly; any other extension
/// (normally .mp4) is tried with H.264 (`avc1`, plays in browsers) through OpenCV's FFmpeg
/// backend, and when that cannot open, MJPG in "<stem>.avi" beside it (OpenCV's built-in
/// writer, always available). path() reports the file actually written.
///
/// While writing, frames go to "<stem>.part<ext>" (the container extension is kept so the
/// backend picks the right muxer); close() renames it onto path(), replacing an older file of
/// that name. A sink closed (or destroyed) after zero frames removes its part file and leaves
/// nothing.
class VideoSink final : public FrameSink {
 public:
  /// Opens the video, creating missing parent folders. Throws InputError naming the path when
  /// neither writer can open; std::invalid_argument for an empty size or fps <= 0.
  VideoSink(std::filesystem::path path, cv::Size frame_size, double fps);
  /// If close() was not called: finishes the container but keeps the part name, so the
  /// final path never holds a video whose run did not complete (call close() when stopping
  /// on request, e.g. Ctrl-C, to keep the video under its final name). Never throws.
  ~VideoSink() override;
  VideoSink(const VideoSink&) = delete;
  VideoSink& operator=(const VideoSink&) = delete;

  void write(const cv::Mat& bgr) override;
  /// Releases the writer and checks the part file: it must open as a video and decode its
  /// first frame (a full disk leaves an MP4 without its index). Throws InputError naming the
  /// path when it does not; the part file then stays and nothing is renamed. Idempotent.
  void finish();
  /// finish(), then renames the part file onto path(). Throws InputError naming the path when
  /// the video is incomplete or the rename fails.
  void close() override;
  [[nodiscard]] int frames_written() const override { return frames_; }

  /// The final file: the requested path, or the .avi fallback.
  [[nodiscard]] const std::filesystem::path& path() const { return path_; }
  /// The temporary file written until close().
  [[nodiscard]] const std::filesystem::path& part_path() const { return part_; }
  /// "avc1" or "MJPG".
  [[nodiscard]] std::string_view codec() const { return codec_; }
  /// Whether the H.264 writer could not open and MJPG was used instead of the requested file.
  [[nodiscard]] bool fell_back() const { return fell_back_; }
  [[nodiscard]] cv::Size frame_size() const { return size_; }
  [[nodiscard]] bool is_open() const { return open_; }

 private:
  std::filesystem::path path_, part_;
  std::string codec_;
  cv::Size size_;
  cv::VideoWriter writer_;
  int frames_ = 0;
  bool open_ = false;
  bool finished_ = false;
  bool fell_back_ = false;
};

/// A folder of frames named frame_000001.png, frame_000002.png, ... in write order. Each file
/// is written as "frame_NNNNNN.part.png" and renamed, so a listed PNG is always complete.
class PngSink final : public FrameSink {
 public:
  /// Creates `dir` (and parents). Throws InputError naming the folder when it cannot be
  /// created or is not a folder. `compression` is the zlib level (0-9; 1 is fast and only a
  /// little larger).
  explicit PngSink(std::filesystem::path dir, int first_number = 1, int compression = 1);

  /// Writes the next frame (CV_8UC1 or CV_8UC3). Throws InputError naming the file when it
  /// cannot be written.
  void write(const cv::Mat& bgr) override;
  void close() override { closed_ = true; }
  [[nodiscard]] int frames_written() const override { return frames_; }

  [[nodiscard]] const std::filesystem::path& dir() const { return dir_; }
  /// The file the next write() creates.
  [[nodiscard]] std::filesystem::path next_path() const;

 private:
  std::filesystem::path dir_;
  int next_ = 1;
  int compression_ = 1;
  int frames_ = 0;
  bool closed_ = false;
};

}  // namespace egotrack
