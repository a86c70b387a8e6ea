#include "progress.hpp"

#include <unistd.h>

#include <cstdlib>

#include <cmath>
#include <iterator>
#include <memory>
#include <mutex>

#include <fmt/format.h>
#include <opencv2/core/utils/logger.hpp>
#include <spdlog/sinks/sink.h>
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

namespace egotrack::cli {
namespace {

// One progress line at a time shares stderr with the log; this guards both.
std::mutex& draw_mutex() {
  static std::mutex m;
  return m;
}
Progress* active_progress = nullptr;  // guarded by draw_mutex()

constexpr auto kRedrawInterval = std::chrono::milliseconds(100);  // <= 10 redraws a second

void append_clock(std::string& out, double seconds) {
  const long total = std::lround(std::max(0.0, seconds));
  fmt::format_to(std::back_inserter(out), "{:02}:{:02}", total / 60, total % 60);
}

void append_line(std::string& out, std::string_view label, int done, int total, double elapsed) {
  const double rate = (done > 0 && elapsed > 0.0) ? done / elapsed : 0.0;
  if (total > 0) {
    fmt::format_to(std::back_inserter(out), "{}  {}/{}  ", label, done, total);
  } else {
    fmt::format_to(std::back_inserter(out), "{}  {}  ", label, done);
  }
  if (rate > 0.0) {
    fmt::format_to(std::back_inserter(out), "{:.1f} frames/s", rate);
  } else {
    out += "-- frames/s";
  }
  if (total > 0) {
    out += "  ETA ";
    if (done >= total) {
      append_clock(out, 0.0);
    } else if (rate > 0.0) {
      append_clock(out, (total - done) / rate);
    } else {
      out += "--:--";
    }
  }
}

}  // namespace

// Log messages go through here: erase the progress line, log, draw it again.
class ProgressSink final : public spdlog::sinks::sink {
 public:
  ProgressSink() : inner_(std::make_shared<spdlog::sinks::stderr_color_sink_mt>()) {}
  void log(const spdlog::details::log_msg& msg) override {
    std::lock_guard lock(draw_mutex());
    Progress* p = active_progress;
    if (p != nullptr) p->erase_locked();
    inner_->log(msg);
    inner_->flush();
    if (p != nullptr && p->drawn_) p->draw_locked();
  }
  void flush() override { inner_->flush(); }
  void set_pattern(const std::string& pattern) override { inner_->set_pattern(pattern); }
  void set_formatter(std::unique_ptr<spdlog::formatter> formatter) override {
    inner_->set_formatter(std::move(formatter));
  }

 private:
  std::shared_ptr<spdlog::sinks::sink> inner_;
};

bool stderr_is_terminal() { return ::isatty(STDERR_FILENO) == 1; }

void setup_logging(int verbosity, bool quiet) {
  auto logger = std::make_shared<spdlog::logger>("egotrack", std::make_shared<ProgressSink>());
  spdlog::level::level_enum level = spdlog::level::info;
  if (quiet) {
    level = spdlog::level::warn;
  } else if (verbosity == 1) {
    level = spdlog::level::debug;
  } else if (verbosity >= 2) {
    level = spdlog::level::trace;
  }
  logger->set_level(level);
  // Same shape as main()'s "egotrack: error: ..."; with -v, times help read stage costs.
  logger->set_pattern(level <= spdlog::level::debug ? "egotrack: [%H:%M:%S.%e] %^%l%$: %v" : "egotrack: %^%l%$: %v");
  logger->flush_on(spdlog::level::warn);
  spdlog::set_default_logger(std::move(logger));
  // OpenCV's video backends print their probes of an input they cannot open (GStreamer's
  // "pipeline have not been created" and an OpenCV exception trace, FFmpeg's "moov atom not
  // found", a missing camera by index) before our own one-line error, which names the input.
  // Without -v they are silenced; -v shows OpenCV's warnings, and OPENCV_LOG_LEVEL /
  // OPENCV_FFMPEG_LOGLEVEL set by the user are kept.
  if (verbosity == 0) {
    ::setenv("OPENCV_FFMPEG_LOGLEVEL", "-8", /*overwrite=*/0);  // AV_LOG_QUIET; read at FFmpeg's first use
    if (std::getenv("OPENCV_LOG_LEVEL") == nullptr) cv::utils::logging::setLogLevel(cv::utils::logging::LOG_LEVEL_SILENT);
  }
}

Progress::Progress(std::string label, int total, bool enabled) : Progress(std::move(label), total, enabled, stderr) {}

Progress::Progress(std::string label, int total, bool enabled, std::FILE* out)
    : label_(std::move(label)), total_(total), out_(out), start_(Clock::now()), last_draw_(start_) {
  if (!enabled || out_ == nullptr || ::isatty(::fileno(out_)) != 1) return;
  std::lock_guard lock(draw_mutex());
  if (active_progress != nullptr) return;  // another line is on screen
  active_progress = this;
  enabled_ = true;
  buffer_.reserve(label_.size() + 96);
}

Progress::~Progress() { finish(); }

void Progress::update(int done) {
  if (!enabled_ || finished_) return;
  done_ = done;
  const auto now = Clock::now();
  const bool last = total_ > 0 && done >= total_;
  if (drawn_ && !last && now - last_draw_ < kRedrawInterval) return;
  last_draw_ = now;
  std::lock_guard lock(draw_mutex());
  draw_locked();
}

void Progress::update(int done, std::string_view note) {
  note_.assign(note);
  update(done);
}

void Progress::finish() {
  if (finished_) return;
  finished_ = true;
  if (!enabled_) return;
  std::lock_guard lock(draw_mutex());
  if (drawn_) {
    draw_locked();
    std::fputc('\n', out_);
    std::fflush(out_);
  }
  drawn_ = false;
  if (active_progress == this) active_progress = nullptr;
}

void Progress::draw_locked() {
  const double elapsed = std::chrono::duration<double>(Clock::now() - start_).count();
  buffer_.assign(1, '\r');
  append_line(buffer_, label_, done_, total_, elapsed);
  if (!note_.empty()) (buffer_ += "  ") += note_;
  const std::size_t width = buffer_.size() - 1;
  if (width < width_) buffer_.append(width_ - width, ' ');  // blank what the last line left
  width_ = width;
  std::fwrite(buffer_.data(), 1, buffer_.size(), out_);
  std::fflush(out_);
  drawn_ = true;
}

void Progress::erase_locked() {
  if (!drawn_) return;
  buffer_.assign(1, '\r');
  buffer_.append(width_, ' ');
  buffer_ += '\r';
  std::fwrite(buffer_.data(), 1, buffer_.size(), out_);
  std::fflush(out_);
  width_ = 0;
}

std::string Progress::format_line(std::string_view label, int done, int total, double elapsed_seconds) {
  std::string out;
  append_line(out, label, done, total, elapsed_seconds);
  return out;
}

}  // namespace egotrack::cli
