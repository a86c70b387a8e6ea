// The progress line, log set-up and SIGINT/SIGTERM handling of the egotrack program.
#include <gtest/gtest.h>

// The pieces under test live in apps/ (egotrack_appcore); without the program there is
// nothing to test.
#if !__has_include("progress.hpp")
TEST(Progress, NeedsTheProgram) { GTEST_SKIP() << "built with EGOTRACK_BUILD_APP=OFF"; }
#else

#include <fcntl.h>
#include <pty.h>
#include <termios.h>
#include <unistd.h>

#include <chrono>
#include <csignal>
#include <cstdio>
#include <string>

#include <spdlog/spdlog.h>

#include "progress.hpp"
#include "run_control.hpp"
#include "test_support.hpp"

using namespace egotrack::cli;

namespace {

// A pseudo-terminal: the slave side looks like a terminal to isatty(), the master side lets
// the test read what was drawn.
class Pty {
 public:
  Pty() {
    if (::openpty(&master_, &slave_, nullptr, nullptr, nullptr) != 0) return;
    termios t{};
    ::tcgetattr(slave_, &t);
    ::cfmakeraw(&t);  // no "\n" -> "\r\n" translation: read back exactly what was written
    ::tcsetattr(slave_, TCSANOW, &t);
    ::fcntl(master_, F_SETFL, ::fcntl(master_, F_GETFL) | O_NONBLOCK);
    out_ = ::fdopen(::dup(slave_), "w");
  }
  ~Pty() {
    if (out_ != nullptr) std::fclose(out_);
    if (slave_ >= 0) ::close(slave_);
    if (master_ >= 0) ::close(master_);
  }
  Pty(const Pty&) = delete;
  Pty& operator=(const Pty&) = delete;

  [[nodiscard]] bool ok() const { return out_ != nullptr; }
  [[nodiscard]] std::FILE* out() const { return out_; }
  [[nodiscard]] int slave() const { return slave_; }
  /// Everything written so far (drains the master; call it often enough not to fill it).
  std::string read() {
    char buffer[4096];
    for (;;) {
      const ssize_t n = ::read(master_, buffer, sizeof buffer);
      if (n <= 0) break;
      text_.append(buffer, static_cast<std::size_t>(n));
    }
    return text_;
  }

 private:
  int master_ = -1, slave_ = -1;
  std::FILE* out_ = nullptr;
  std::string text_;
};

// Points fd 2 somewhere else for the lifetime of the object.
class RedirectStderr {
 public:
  explicit RedirectStderr(int fd) : saved_(::dup(STDERR_FILENO)) {
    std::fflush(stderr);
    ::dup2(fd, STDERR_FILENO);
  }
  ~RedirectStderr() {
    std::fflush(stderr);
    ::dup2(saved_, STDERR_FILENO);
    ::close(saved_);
  }
  RedirectStderr(const RedirectStderr&) = delete;
  RedirectStderr& operator=(const RedirectStderr&) = delete;

 private:
  int saved_;
};

std::size_t count(const std::string& text, char ch) { return static_cast<std::size_t>(std::count(text.begin(), text.end(), ch)); }

}  // namespace

TEST(Progress, LineFormat) {
  EXPECT_EQ(Progress::format_line("track", 120, 500, 5.0), "track  120/500  24.0 frames/s  ETA 00:16");
  EXPECT_EQ(Progress::format_line("track", 500, 500, 20.0), "track  500/500  25.0 frames/s  ETA 00:00");
  EXPECT_EQ(Progress::format_line("track", 0, 500, 0.0), "track  0/500  -- frames/s  ETA --:--");
  EXPECT_EQ(Progress::format_line("track", 1, 7501, 1.0), "track  1/7501  1.0 frames/s  ETA 125:00");
  EXPECT_EQ(Progress::format_line("synth", 42, 0, 2.0), "synth  42  21.0 frames/s");
}

TEST(Progress, PrintsNothingWhenStderrIsNotATerminal) {
  const auto dir = egotrack::test::scratch("progress_not_a_terminal");
  const auto file = dir / "stderr.txt";
  const int fd = ::open(file.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  ASSERT_GE(fd, 0);
  {
    RedirectStderr redirect(fd);
    EXPECT_FALSE(stderr_is_terminal());
    Progress p("track", 100, true);
    EXPECT_FALSE(p.enabled());
    for (int i = 1; i <= 100; ++i) p.update(i);
    p.finish();
  }
  ::close(fd);
  EXPECT_EQ(std::filesystem::file_size(file), 0u);
}

TEST(Progress, DrawsOnATerminalRateLimitedAndEndsTheLine) {
  Pty pty;
  if (!pty.ok()) GTEST_SKIP() << "no pseudo-terminal available";
  const auto start = std::chrono::steady_clock::now();
  {
    Progress p("track", 2000, true, pty.out());
    ASSERT_TRUE(p.enabled());
    for (int i = 1; i <= 2000; ++i) {
      p.update(i);
      if (i % 200 == 0) (void)pty.read();
    }
    p.finish();
    p.finish();  // idempotent: no second newline
  }
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  const std::string text = pty.read();
  ASSERT_FALSE(text.empty());
  EXPECT_EQ(text.front(), '\r');
  EXPECT_EQ(text.back(), '\n');
  EXPECT_EQ(count(text, '\n'), 1u);
  EXPECT_NE(text.find("track  2000/2000"), std::string::npos) << text;
  EXPECT_NE(text.find("ETA 00:00"), std::string::npos) << text;
  // First update, last update (drawn at once), finish; in between at most 10 a second.
  const std::size_t draws = count(text, '\r');
  EXPECT_GE(draws, 2u);
  EXPECT_LE(static_cast<double>(draws), 3.0 + 10.0 * seconds) << draws << " draws in " << seconds << " s";
}

TEST(Progress, DisabledOnATerminalDrawsNothingAndOnlyOneLineAtATime) {
  Pty pty;
  if (!pty.ok()) GTEST_SKIP() << "no pseudo-terminal available";
  {
    Progress quiet("track", 10, false, pty.out());
    EXPECT_FALSE(quiet.enabled());
    for (int i = 1; i <= 10; ++i) quiet.update(i);
  }
  EXPECT_TRUE(pty.read().empty());
  Progress first("first", 10, true, pty.out());
  Progress second("second", 10, true, pty.out());
  EXPECT_TRUE(first.enabled());
  EXPECT_FALSE(second.enabled());
  second.update(5);
  first.update(5);
  first.finish();
  const std::string text = pty.read();
  EXPECT_EQ(text.find("second"), std::string::npos) << text;
  EXPECT_NE(text.find("first  5/10"), std::string::npos) << text;
}

TEST(Progress, LogMessagesEraseAndRedrawTheLine) {
  Pty pty;
  if (!pty.ok()) GTEST_SKIP() << "no pseudo-terminal available";
  std::string text;
  {
    RedirectStderr redirect(pty.slave());
    ASSERT_TRUE(stderr_is_terminal());
    setup_logging(0, false);
    Progress p("track", 10, true);
    ASSERT_TRUE(p.enabled());
    p.update(3);
    spdlog::info("halfway there");
    p.update(10);
    p.finish();
    spdlog::default_logger()->flush();
    std::fflush(stderr);
    text = pty.read();
  }
  setup_logging(0, false);  // back to the real stderr
  const auto line = text.find("track  3/10");
  const auto text_end = text.find("halfway there\n");
  ASSERT_NE(line, std::string::npos) << text;
  ASSERT_NE(text_end, std::string::npos) << text;
  const auto message = text.rfind("egotrack: ", text_end);  // the level may be coloured
  ASSERT_NE(message, std::string::npos) << text;
  ASSERT_LT(line, message);
  // Between the line and the message: "\r", blanks over the whole line, "\r".
  const std::size_t erase = text.find('\r', line);
  ASSERT_LT(erase, message) << text;
  const std::size_t width = erase - line;
  EXPECT_EQ(text.substr(erase + 1, width), std::string(width, ' '));
  EXPECT_EQ(erase + 2 + width, message) << text;
  EXPECT_EQ(text[erase + 1 + width], '\r');
  // And after the message the line comes back before it moves on.
  EXPECT_NE(text.find("track  3/10", message), std::string::npos) << text;
  EXPECT_NE(text.find("track  10/10", message), std::string::npos) << text;
}

TEST(Logging, VerbosityLevels) {
  setup_logging(0, false);
  EXPECT_EQ(spdlog::default_logger()->level(), spdlog::level::info);
  setup_logging(1, false);
  EXPECT_EQ(spdlog::default_logger()->level(), spdlog::level::debug);
  setup_logging(2, false);
  EXPECT_EQ(spdlog::default_logger()->level(), spdlog::level::trace);
  setup_logging(5, false);
  EXPECT_EQ(spdlog::default_logger()->level(), spdlog::level::trace);
  setup_logging(2, true);
  EXPECT_EQ(spdlog::default_logger()->level(), spdlog::level::warn);
  setup_logging(0, false);
}

TEST(StopRequest, FirstSignalSetsTheFlagAndDoesNotKill) {
  StopRequest::install();
  StopRequest::reset();
  EXPECT_FALSE(StopRequest::requested());
  EXPECT_EQ(StopRequest::signal_number(), 0);
  ASSERT_EQ(std::raise(SIGINT), 0);
  EXPECT_TRUE(StopRequest::requested());  // and we are still here
  EXPECT_EQ(StopRequest::signal_number(), SIGINT);

  StopRequest::reset();
  EXPECT_FALSE(StopRequest::requested());
  ASSERT_EQ(std::raise(SIGTERM), 0);
  EXPECT_TRUE(StopRequest::requested());
  EXPECT_EQ(StopRequest::signal_number(), SIGTERM);
  StopRequest::reset();
}

TEST(StopRequestDeathTest, SecondSignalEndsTheProcess) {
  GTEST_FLAG_SET(death_test_style, "threadsafe");
  EXPECT_EXIT(
      {
        StopRequest::install();
        StopRequest::reset();
        std::raise(SIGINT);
        if (!StopRequest::requested()) std::_Exit(3);
        std::raise(SIGINT);
        std::_Exit(4);  // not reached: the second signal kills
      },
      testing::KilledBySignal(SIGINT), "stopping after the current frame");
  EXPECT_EXIT(
      {
        StopRequest::install();
        StopRequest::reset();
        std::raise(SIGTERM);
        std::raise(SIGINT);  // any second stop signal
        std::_Exit(4);
      },
      testing::KilledBySignal(SIGINT), "");
}

#endif  // __has_include("progress.hpp")
