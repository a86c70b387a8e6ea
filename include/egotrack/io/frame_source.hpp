#pragma once
/// @file frame_source.hpp
/// Where frames come from, in one place: a FrameSource interface over files (FrameSequence:
/// folders, videos), live inputs (LiveSource: cameras, /dev/videoN, RTSP/HTTP URLs, GStreamer
/// pipelines, or a video file played at its frame rate as a stand-in camera), and
/// make_frame_source() that picks one from what the user typed. A new kind of source (a
/// rosbag) implements FrameSource and gets a case in make_frame_source().

#include <chrono>
#include <filesystem>
#include <functional>
#include <memory>
#include <string>
#include <string_view>

#include <opencv2/core.hpp>

#include "egotrack/core/types.hpp"

namespace egotrack {

struct FrameSequenceOptions;

/// What a source counted so far (live sources drop frames; files never do).
struct SourceStats {
  long long captured = 0;  ///< Frames the source received (delivered + dropped).
  long long delivered = 0; ///< Frames handed out by next().
  long long dropped = 0;   ///< Frames replaced by a newer one before anyone took them.
};

/// A stream of frames, read in order.
class FrameSource {
 public:
  using Clock = std::chrono::steady_clock;
  virtual ~FrameSource() = default;
  /// Fills `frame` with the next frame (color BGR and gray, resized if asked), reusing its
  /// buffers where the source can; false at the end. Throws InputError for bad input.
  virtual bool next(Frame& frame) = 0;
  /// Frames it will yield, 0 when unknown (a camera).
  [[nodiscard]] virtual int size() const = 0;
  /// Frames per second of the input (nominal 30 when it does not say).
  [[nodiscard]] virtual double fps() const = 0;
  /// Factors (x, y) that carry delivered pixels back to the input's (see FrameSequence).
  [[nodiscard]] virtual cv::Point2d to_input_scale() const = 0;
  /// Where warnings go (skipped images, ...).
  virtual void set_warning_handler(std::function<void(const std::string&)> handler) = 0;
  /// Whether frames arrive in real time and may be dropped (cameras, streams).
  [[nodiscard]] virtual bool live() const { return false; }
  /// Counts so far (captured = delivered and dropped = 0 for files).
  [[nodiscard]] virtual SourceStats stats() const { return {}; }
  /// When the frame last returned by next() was captured (live sources; now() for files), so
  /// the caller can measure its latency from capture to result.
  [[nodiscard]] virtual Clock::time_point captured_at() const { return Clock::now(); }
};

/// How a live input is opened and paced.
struct LiveOptions {
  /// Longest wait for the input to open, and for each frame once it is open, seconds. A URL
  /// that does not answer fails after this (InputError), never hangs.
  double timeout_seconds = 10.0;
  /// Deliver a video file's frames at its frame rate (a stand-in camera); cameras and streams
  /// are paced by themselves.
  bool pace_files = true;
  cv::Size resize{};  ///< Resize every frame to this (0x0 = keep).
};

/// What kind of live input `spec` names: a camera index ("0"), a V4L2 device ("/dev/video0"),
/// a URL (rtsp://, rtsps://, http://, https://, udp://, tcp://, rtmp://), or a GStreamer
/// pipeline (contains " ! "). Empty for anything else (a file or folder).
[[nodiscard]] std::string_view live_input_kind(std::string_view spec);

/// A live input read by a capture thread that keeps only the newest frame: a frame that
/// arrives while the previous one is still waiting replaces it and counts as dropped, so a
/// slow consumer never builds a queue. Frame::index counts every captured frame from 1
/// (dropped ones included), Frame::timestamp is seconds since the first frame.
class LiveSource final : public FrameSource {
 public:
  /// Opens `spec` (live_input_kind(), or a video file played at its frame rate). Waits at most
  /// options.timeout_seconds; throws InputError "<spec>: cannot open camera ..." /
  /// "... did not open within N s" when it cannot.
  LiveSource(std::string spec, LiveOptions options = {});
  ~LiveSource() override;
  LiveSource(const LiveSource&) = delete;
  LiveSource& operator=(const LiveSource&) = delete;

  /// Waits for the newest frame; false when the input ended (or stop() was called). Throws
  /// InputError when no frame came within the timeout.
  bool next(Frame& frame) override;
  [[nodiscard]] int size() const override { return 0; }
  [[nodiscard]] double fps() const override;
  [[nodiscard]] cv::Point2d to_input_scale() const override;
  void set_warning_handler(std::function<void(const std::string&)> handler) override;
  [[nodiscard]] bool live() const override { return true; }
  [[nodiscard]] SourceStats stats() const override;
  [[nodiscard]] Clock::time_point captured_at() const override;
  /// Ends capturing; next() then returns false. Idempotent.
  void stop();

 private:
  struct Shared;
  /// The capture thread: opens the input, then keeps the newest frame in the shared slot.
  static void capture_loop(const std::shared_ptr<Shared>& s, std::string_view kind, LiveOptions options);
  std::shared_ptr<Shared> shared_;  // shared with the capture thread (which may outlive us)
  cv::Size input_size_;
  LiveOptions options_;
  Clock::time_point captured_at_{};
};

/// A source for what the user typed: a live input (live_input_kind()) or, with `live`, a video
/// file played through the live path; otherwise a FrameSequence (folder, image, video file).
[[nodiscard]] std::unique_ptr<FrameSource> make_frame_source(const std::string& spec,
                                                             const FrameSequenceOptions& options, bool live = false,
                                                             double timeout_seconds = 10.0);

}  // namespace egotrack
