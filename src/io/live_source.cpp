#include <algorithm>
#include <cctype>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <mutex>
#include <thread>

#include <fmt/format.h>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include "egotrack/core/error.hpp"
#include "egotrack/io/frame_sequence.hpp"
#include "egotrack/io/frame_source.hpp"

namespace egotrack {

using Clock = FrameSource::Clock;

namespace {

/// OpenCV's exception texts span lines; errors here are one line.
std::string first_line(const std::string& text) {
  const auto end = text.find_first_of("\r\n");
  return end == std::string::npos ? text : text.substr(0, end);
}

}  // namespace

std::string_view live_input_kind(std::string_view spec) {
  if (spec.empty()) return {};
  if (std::all_of(spec.begin(), spec.end(), [](unsigned char c) { return std::isdigit(c) != 0; })) return "camera";
  if (spec.rfind("/dev/video", 0) == 0) return "device";
  for (std::string_view scheme : {"rtsp://", "rtsps://", "http://", "https://", "udp://", "tcp://", "rtmp://"}) {
    if (spec.rfind(scheme, 0) == 0) return "url";
  }
  if (spec.find(" ! ") != std::string_view::npos) return "gstreamer";
  return {};
}

/// What the capture thread and the consumer share. The thread holds its own shared_ptr, so a
/// capture stuck inside a backend (a URL that never answers) can be abandoned safely.
struct LiveSource::Shared {
  std::string spec;
  std::mutex mutex;
  std::condition_variable changed;
  bool opened = false, open_failed = false, ended = false, stop = false;
  std::string error;
  double fps = 30.0;
  // The newest frame not yet taken, and the one being filled (swapped: no fresh memory).
  cv::Mat slot, filling;
  bool slot_full = false;
  long long slot_index = 0;
  Clock::time_point slot_time{};
  Clock::time_point first_time{};
  SourceStats stats;
  std::function<void(const std::string&)> warn = [](const std::string& m) {
    std::fprintf(stderr, "egotrack: warning: %s\n", m.c_str());
  };
};

void LiveSource::capture_loop(const std::shared_ptr<Shared>& s, std::string_view kind, LiveOptions options) {
  cv::VideoCapture capture;
  const int timeout_ms = static_cast<int>(std::lround(options.timeout_seconds * 1000.0));
  try {
    if (kind == "camera") {
      capture.open(std::stoi(s->spec), cv::CAP_ANY);
    } else if (kind == "device") {
      capture.open(s->spec, cv::CAP_V4L2);
    } else if (kind == "gstreamer") {
      capture.open(s->spec, cv::CAP_GSTREAMER);
    } else {
      // URLs and files through FFmpeg, which gives up by itself after the timeouts.
      capture.open(s->spec, cv::CAP_FFMPEG,
                   {cv::CAP_PROP_OPEN_TIMEOUT_MSEC, timeout_ms, cv::CAP_PROP_READ_TIMEOUT_MSEC, timeout_ms});
    }
  } catch (const cv::Exception& e) {
    std::lock_guard lock(s->mutex);
    s->error = e.what();
  }
  const bool pace = kind.empty() && options.pace_files;
  {
    std::lock_guard lock(s->mutex);
    if (!capture.isOpened()) {
      s->open_failed = true;
      s->changed.notify_all();
      return;
    }
    const double fps = capture.get(cv::CAP_PROP_FPS);
    if (std::isfinite(fps) && fps > 0 && fps < 1000) s->fps = fps;
    s->opened = true;
    s->changed.notify_all();
  }
  const auto period = std::chrono::duration<double>(1.0 / s->fps);
  Clock::time_point start{};
  for (long long n = 0;; ++n) {
    {
      std::lock_guard lock(s->mutex);
      if (s->stop) break;
    }
    bool ok = false;
    try {
      ok = capture.read(s->filling) && !s->filling.empty();
    } catch (const cv::Exception&) {
      ok = false;
    }
    if (!ok) break;
    const auto now = Clock::now();
    if (n == 0) start = now;
    if (pace) {
      // A file stands in for a camera: frame n becomes available at start + n / fps.
      std::this_thread::sleep_until(start + std::chrono::duration_cast<Clock::duration>(period * static_cast<double>(n)));
    }
    std::lock_guard lock(s->mutex);
    if (s->stop) break;
    if (s->slot_full) ++s->stats.dropped;
    ++s->stats.captured;
    std::swap(s->slot, s->filling);
    s->slot_full = true;
    s->slot_index = s->stats.captured;
    s->slot_time = Clock::now();
    if (n == 0) s->first_time = s->slot_time;
    s->changed.notify_all();
  }
  std::lock_guard lock(s->mutex);
  s->ended = true;
  s->changed.notify_all();
}

LiveSource::LiveSource(std::string spec, LiveOptions options) : shared_(std::make_shared<Shared>()), options_(options) {
  if (!(options.timeout_seconds > 0 && options.timeout_seconds <= 3600))
    throw ConfigError(fmt::format("live timeout ({} s) must lie in (0, 3600]", options.timeout_seconds));
  shared_->spec = std::move(spec);
  const std::string_view kind = live_input_kind(shared_->spec);
  std::string what = kind.empty() ? "video" : std::string(kind);
  if (kind.empty()) {
    std::error_code ec;
    if (!std::filesystem::is_regular_file(shared_->spec, ec))
      throw InputError(fmt::format("{}: no such video file (and not a camera, device, URL or pipeline)", shared_->spec));
  }
  // Opening happens on the capture thread, so that a backend that ignores its timeout (a URL
  // that accepts and never answers) cannot hold the caller beyond the bounded wait.
  // The backend gets the timeout itself (FFmpeg's open/read timeouts) and normally gives up
  // first, ending its thread; our own wait, a little longer, is the backstop.
  const auto start = Clock::now();
  std::thread(capture_loop, shared_, kind, options).detach();
  std::unique_lock lock(shared_->mutex);
  const auto wait = std::chrono::duration<double>(options.timeout_seconds + 2.0);
  const bool answered = shared_->changed.wait_for(lock, wait, [&] { return shared_->opened || shared_->open_failed; });
  const double waited = std::chrono::duration<double>(Clock::now() - start).count();
  if (!answered || (shared_->open_failed && waited >= 0.9 * options.timeout_seconds)) {
    shared_->stop = true;  // the thread ends as soon as its backend returns
    throw InputError(fmt::format("{}: {} did not open within {:g} s (--timeout)", shared_->spec, what,
                                 options.timeout_seconds));
  }
  if (shared_->open_failed) {
    shared_->stop = true;
    throw InputError(fmt::format("{}: cannot open {}{}{}", shared_->spec, what,
                                 kind == "camera" || kind == "device" ? " (no such camera, or it is busy)" : "",
                                 shared_->error.empty() ? "" : ": " + first_line(shared_->error)));
  }
}

LiveSource::~LiveSource() { stop(); }

void LiveSource::stop() {
  std::lock_guard lock(shared_->mutex);
  shared_->stop = true;
  shared_->changed.notify_all();
}

bool LiveSource::next(Frame& frame) {
  std::unique_lock lock(shared_->mutex);
  const auto wait = std::chrono::duration<double>(options_.timeout_seconds);
  if (!shared_->changed.wait_for(lock, wait, [&] { return shared_->slot_full || shared_->ended || shared_->stop; })) {
    throw InputError(fmt::format("{}: no frame within {:g} s", shared_->spec, options_.timeout_seconds));
  }
  if (!shared_->slot_full) return false;
  // Copy out of the slot (a memcpy into the frame's own buffer, reused): the slot and the
  // capture thread's buffer then ping-pong without fresh memory, and the caller may keep
  // shallow copies of earlier frames.
  const cv::Mat& color = shared_->slot;
  if (input_size_.empty()) input_size_ = color.size();
  if (color.size() != input_size_)
    throw InputError(fmt::format("{}: frame size {}x{} differs from the first frame's {}x{}", shared_->spec,
                                 color.cols, color.rows, input_size_.width, input_size_.height));
  if (color.channels() == 1) {
    cv::cvtColor(color, frame.color, cv::COLOR_GRAY2BGR);
  } else if (!options_.resize.empty() && options_.resize != color.size()) {
    const bool shrink = options_.resize.area() < color.size().area();
    cv::resize(color, frame.color, options_.resize, 0, 0, shrink ? cv::INTER_AREA : cv::INTER_LINEAR);
  } else {
    color.copyTo(frame.color);
  }
  if (color.channels() == 1 && !options_.resize.empty() && options_.resize != color.size())
    cv::resize(frame.color.clone(), frame.color, options_.resize, 0, 0, cv::INTER_AREA);
  shared_->slot_full = false;
  frame.index = static_cast<int>(shared_->slot_index);
  frame.timestamp = std::chrono::duration<double>(shared_->slot_time - shared_->first_time).count();
  captured_at_ = shared_->slot_time;
  ++shared_->stats.delivered;
  lock.unlock();
  frame.source = shared_->spec;
  cv::cvtColor(frame.color, frame.gray, cv::COLOR_BGR2GRAY);
  return true;
}

double LiveSource::fps() const {
  std::lock_guard lock(shared_->mutex);
  return shared_->fps;
}

cv::Point2d LiveSource::to_input_scale() const {
  if (input_size_.empty() || options_.resize.empty()) return {1.0, 1.0};
  return {static_cast<double>(input_size_.width) / options_.resize.width,
          static_cast<double>(input_size_.height) / options_.resize.height};
}

void LiveSource::set_warning_handler(std::function<void(const std::string&)> handler) {
  std::lock_guard lock(shared_->mutex);
  if (handler) shared_->warn = std::move(handler);
}

SourceStats LiveSource::stats() const {
  std::lock_guard lock(shared_->mutex);
  return shared_->stats;
}

FrameSource::Clock::time_point LiveSource::captured_at() const { return captured_at_; }

std::unique_ptr<FrameSource> make_frame_source(const std::string& spec, const FrameSequenceOptions& options, bool live,
                                               double timeout_seconds) {
  if (live || !live_input_kind(spec).empty()) {
    if (options.stride != 1 || options.first != 1 || options.last != 0)
      throw ConfigError(fmt::format("{}: --stride, --first and --last do not apply to a live input", spec));
    validate(options);
    LiveOptions lo;
    lo.timeout_seconds = timeout_seconds;
    lo.resize = options.resize;
    return std::make_unique<LiveSource>(spec, lo);
  }
  return std::make_unique<FrameSequence>(spec, options);
}

}  // namespace egotrack
