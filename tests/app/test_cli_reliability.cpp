// The reproductions of issue 18 as tests: values the validator used to accept and the run then
// crashed or ran away on, flags that bypassed validation, outputs lost or mixed (a full disk,
// a second run, an interrupt, clashing paths, --frames-dir over the input), --strict letting
// corrupt input through. docs/reliability.md lists every promise and the test that holds it.
#include <gtest/gtest.h>

#include <chrono>
#include <csignal>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <fcntl.h>
#include <sys/file.h>
#include <sys/wait.h>
#include <unistd.h>

#include <nlohmann/json.hpp>
#include <opencv2/videoio.hpp>

#include "egotrack/core/error.hpp"
#include "egotrack/io/ego_csv.hpp"
#include "egotrack/io/frame_sequence.hpp"
#include "egotrack/io/mot.hpp"
#include "egotrack/synthetic/planar_scene.hpp"
#include "test_support.hpp"

using namespace egotrack;
namespace fs = std::filesystem;

namespace {

using test::capture;
using test::read_file;

std::string cli() { return test::cli().string(); }

fs::path make_sequence(const std::string& name, int frames, cv::Size size = {160, 120}, const char* format = "png") {
  const auto dir = test::scratch("cli_reliability/" + name);
  const auto r = capture(cli() + " synth " + dir.string() + " --frames " + std::to_string(frames) + " --size " +
                         std::to_string(size.width) + "x" + std::to_string(size.height) + " --format " + format +
                         " --objects 2");
  EXPECT_EQ(r.status, 0) << r.text;
  return dir;
}

void write_file(const fs::path& p, const std::string& text) { std::ofstream(p, std::ios::binary) << text; }

/// A one-line error on a value that must be refused before the run: exit 2, names the key.
void expect_refused(const std::string& args, const std::string& names) {
  const auto start = std::chrono::steady_clock::now();
  const auto r = capture(cli() + " " + args);
  EXPECT_EQ(r.status, 2) << args << "\n" << r.text;
  EXPECT_NE(r.text.find(names), std::string::npos) << args << "\n" << r.text;
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(), 30.0) << args;
}

}  // namespace

// Reproductions 1, 2 and 9: values config --check called ok crashed (SIGSEGV), ran away (24 GB,
// past 60 s) or failed with a raw OpenCV error. The sweep (tests/pipeline/test_config_sweep)
// covers every key and the validator itself; these are the reported command lines.
TEST(Reliability, ValuesThatCrashedOrRanAwayAreRefusedNamingTheKey) {
  const auto seq = make_sequence("values", 4);
  const auto out = test::scratch("cli_reliability/values_out");
  for (const char* set : {"ego.features.min_distance=1e12", "ego.features.min_distance=1e300",
                          "ego.features.min_distance=.inf", "compensation.blur=2147483647", "compensation.blur=99999",
                          "ego.features.max_features=1000000000", "ego.features.klt_window=2147483647",
                          "compensation.margin=1000000"}) {
    const std::string key = std::string(set).substr(0, std::string(set).find('='));
    expect_refused("track " + seq.string() + " -o " + out.string() + " --no-video --quiet --set " + set, key);
  }
}

// Reproduction 10: flags that set a key are parsed and bounded as --set is.
TEST(Reliability, FlagsGoThroughTheKeysValidation) {
  const auto seq = make_sequence("flags", 3);
  const auto out = test::scratch("cli_reliability/flags_out");
  const std::string track = "track " + seq.string() + " -o " + out.string() + " --no-video --quiet ";
  const std::string detect = "detect " + seq.string() + " --boxes " + (out / "b.txt").string() + " --quiet ";
  expect_refused(detect + "--threshold nan", "detection.threshold");
  expect_refused(detect + "--threshold -0.5", "detection.threshold");
  expect_refused(detect + "--min-pixels -5", "detection.min_pixels");
  expect_refused(track + "--threads -5", "threads");
  expect_refused(track + "--seed -5", "filter.seed");
  expect_refused(track + "--seed 4294967297", "filter.seed");
  expect_refused(track + "--particles 10:5", "filter.n_min");
  expect_refused("bench --frames 0", "--frames");
}

// Reproduction 11: clashing outputs are refused before the run, and nothing is written.
TEST(Reliability, ClashingOutputPathsAreRefusedBeforeTheRun) {
  const auto seq = make_sequence("clash", 3);
  const auto out = test::scratch("cli_reliability/clash_out");
  const std::string track = "track " + seq.string() + " --no-video --quiet ";
  expect_refused(track + "--ego " + (out / "x.txt").string() + " --tracks " + (out / "x.txt").string(), "x.txt");
  EXPECT_FALSE(fs::exists(out / "x.txt"));
  EXPECT_FALSE(fs::exists(out / "x.txt.part"));
  expect_refused(track + "-o " + out.string() + " --json " + (out / "summary.json").string(), "summary.json");
  fs::create_directories(out / "dir");
  expect_refused(track + "-o " + out.string() + " --tracks " + (out / "dir").string(), "folder");
  EXPECT_FALSE(fs::exists(out / "ego.csv"));
  // detect checks its two outputs the same way, and refuses to write over an input frame.
  const std::string detect = "detect " + seq.string() + " --quiet ";
  expect_refused(detect + "--boxes " + (out / "y.txt").string() + " --ego " + (out / "y.txt").string(), "y.txt");
  EXPECT_FALSE(fs::exists(out / "y.txt.part"));
  expect_refused(detect + "--boxes " + (out / "dir").string(), "folder");
  const std::string frame = read_file(seq / "frame_000001.png");
  expect_refused(detect + "--boxes " + (seq / "frame_000001.png").string(), "frame of the input");
  expect_refused(track + "--tracks " + (seq / "frame_000002.png").string(), "frame of the input");
  EXPECT_EQ(read_file(seq / "frame_000001.png"), frame);
}

// Reproduction 4: --frames-dir over the input folder would overwrite the frames.
TEST(Reliability, FramesDirOverTheInputIsRefused) {
  const auto seq = make_sequence("fdin", 3);
  const std::string before = read_file(seq / "frame_000001.png");
  const auto out = test::scratch("cli_reliability/fdin_out");
  expect_refused("track " + seq.string() + " -o " + out.string() + " --quiet --frames-dir " + seq.string(), "--frames-dir");
  EXPECT_EQ(read_file(seq / "frame_000001.png"), before);
}

// Reproduction 5: a second run on a folder that a run is writing fails at once.
TEST(Reliability, ASecondRunOnALockedOutputFolderFailsAtOnce) {
  const auto seq = make_sequence("lock", 3);
  const auto out = test::scratch("cli_reliability/lock_out");
  // Stand in for the first run: hold its lock.
  const int fd = ::open((out / ".egotrack.lock").c_str(), O_RDWR | O_CREAT, 0644);
  ASSERT_GE(fd, 0);
  ASSERT_EQ(::flock(fd, LOCK_EX | LOCK_NB), 0);
  const auto r = capture(cli() + " track " + seq.string() + " -o " + out.string() + " --no-video --quiet");
  EXPECT_EQ(r.status, 1) << r.text;
  EXPECT_NE(r.text.find("another egotrack run"), std::string::npos) << r.text;
  EXPECT_FALSE(fs::exists(out / "tracks.txt.part")) << "nothing written";
  const auto detect = capture(cli() + " detect " + seq.string() + " --boxes " + (out / "boxes.txt").string() + " --quiet");
  EXPECT_EQ(detect.status, 1) << detect.text;
  EXPECT_NE(detect.text.find("another egotrack run"), std::string::npos) << detect.text;
  EXPECT_FALSE(fs::exists(out / "boxes.txt.part")) << "nothing written";
  ::close(fd);
  const auto again = capture(cli() + " track " + seq.string() + " -o " + out.string() + " --no-video --quiet");
  EXPECT_EQ(again.status, 0) << again.text;
}

// Reproduction 3: a full disk (here: a per-file size limit, which fails writes the same way)
// used to leave a truncated overlay.mp4 over a good one, with exit 0.
TEST(Reliability, AVideoThatCannotBeWrittenWholeReplacesNothing) {
  const auto seq = make_sequence("fulldisk", 20);
  const auto out = test::scratch("cli_reliability/fulldisk_out");
  const std::string run = cli() + " track " + seq.string() + " -o " + out.string() + " --panels --quiet";
  auto r = capture(run);
  ASSERT_EQ(r.status, 0) << r.text;
  const std::string video = read_file(out / "overlay.mp4");
  std::uintmax_t text = 0;
  for (const char* f : {"tracks.txt", "tracks.jsonl", "ego.csv", "summary.json"}) text = std::max(text, fs::file_size(out / f));
  ASSERT_GT(video.size(), 4 * text) << "the limit must hit the video only";
  const auto limit_kb = (video.size() / 2) / 1024;  // bash's ulimit -f counts KiB
  // An ignored SIGXFSZ stays ignored across exec: the write then fails with EFBIG.
  r = capture("bash -c \"trap '' XFSZ; ulimit -f " + std::to_string(limit_kb) + "; " + run + "\"");
  EXPECT_NE(r.status, 0) << r.text;
  EXPECT_NE(r.text.find("overlay"), std::string::npos) << r.text;
  EXPECT_EQ(read_file(out / "overlay.mp4"), video) << "the complete video of the first run stays";
}

namespace {

/// Starts `egotrack <args>`, sends `signals` signals once `part` holds more than 1000 bytes
/// (the run is writing), and returns the wait status.
int interrupted_run(const std::vector<std::string>& args, const fs::path& part, int sig, int signals) {
  const std::string exe = cli();
  std::vector<char*> argv{const_cast<char*>(exe.c_str())};
  for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  const pid_t pid = fork();
  if (pid == 0) {
    execv(exe.c_str(), argv.data());
    _exit(127);
  }
  for (int i = 0; i < 1200; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(25));
    if (fs::exists(part) && fs::file_size(part) > 1000) break;
  }
  for (int i = 0; i < signals; ++i) {
    kill(pid, sig);
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  int status = 0;
  waitpid(pid, &status, 0);
  return status;
}

/// `egotrack track` on `seq` into `out`, interrupted as interrupted_run does.
int interrupted_run(const fs::path& seq, const fs::path& out, int sig, int signals) {
  return interrupted_run({"track", seq.string(), "-o", out.string(), "--quiet"}, out / "tracks.jsonl.part", sig,
                         signals);
}

}  // namespace

// Reproduction 6: an interrupted run exits 130 / 143, says so in summary.json.part, keeps its
// partial outputs under part names and leaves the earlier complete outputs as they were.
TEST(Reliability, AnInterruptedRunReplacesNoCompleteOutput) {
  const auto seq = make_sequence("interrupt", 400, {160, 120});
  for (const int sig : {SIGINT, SIGTERM}) {
    const auto out = test::scratch("cli_reliability/interrupt_out_" + std::to_string(sig));
    for (const char* f : {"tracks.txt", "tracks.jsonl", "ego.csv", "summary.json", "overlay.mp4"}) {
      write_file(out / f, std::string("complete output of an earlier run: ") + f);
    }
    const int status = interrupted_run(seq, out, sig, 1);
    ASSERT_TRUE(WIFEXITED(status)) << "the run ends by itself after one signal";
    EXPECT_EQ(WEXITSTATUS(status), 128 + sig);
    for (const char* f : {"tracks.txt", "tracks.jsonl", "ego.csv", "summary.json", "overlay.mp4"}) {
      EXPECT_EQ(read_file(out / f), std::string("complete output of an earlier run: ") + f) << f;
    }
    const auto summary = nlohmann::json::parse(read_file(out / "summary.json.part"));
    EXPECT_TRUE(summary["interrupted"].get<bool>());
    const int done = summary["frames"].get<int>();
    EXPECT_GT(done, 0);
    EXPECT_LT(done, 400);
    for (const auto& row : read_mot(out / "tracks.txt.part")) EXPECT_LE(row.frame, done);
    EXPECT_TRUE(fs::exists(out / "overlay.part.mp4"));
  }
  // Two quick signals: the run ends at once, and still no final name holds a partial file.
  const auto out = test::scratch("cli_reliability/interrupt_twice");
  write_file(out / "summary.json", "old");
  const int status = interrupted_run(seq, out, SIGINT, 2);
  EXPECT_TRUE(WIFSIGNALED(status) || (WIFEXITED(status) && WEXITSTATUS(status) == 130));
  EXPECT_EQ(read_file(out / "summary.json"), "old");
  EXPECT_FALSE(fs::exists(out / "tracks.txt"));
  EXPECT_FALSE(fs::exists(out / "overlay.mp4"));
}

// Follow-up of reproduction 6: `detect` renamed its partial boxes into place when
// interrupted; now it keeps them under the part names and exits 130 / 143 as track does.
TEST(Reliability, AnInterruptedDetectReplacesNoCompleteOutput) {
  const auto seq = make_sequence("detect_interrupt", 400, {160, 120});
  for (const int sig : {SIGINT, SIGTERM}) {
    const auto out = test::scratch("cli_reliability/detect_interrupt_" + std::to_string(sig));
    for (const char* f : {"boxes.txt", "ego.csv"}) write_file(out / f, std::string("earlier: ") + f);
    const int status = interrupted_run({"detect", seq.string(), "--boxes", (out / "boxes.txt").string(), "--ego",
                                        (out / "ego.csv").string(), "--quiet"},
                                       out / "ego.csv.part", sig, 1);
    ASSERT_TRUE(WIFEXITED(status)) << "the run ends by itself after one signal";
    EXPECT_EQ(WEXITSTATUS(status), 128 + sig);
    for (const char* f : {"boxes.txt", "ego.csv"}) EXPECT_EQ(read_file(out / f), std::string("earlier: ") + f) << f;
    const auto ego = read_ego_csv(out / "ego.csv.part");
    ASSERT_FALSE(ego.empty());
    EXPECT_LT(ego.size(), 399u) << "interrupted before the end";
    for (const auto& row : read_mot(out / "boxes.txt.part")) EXPECT_LE(row.frame, ego.back().frame);
  }
}

// Reproduction 7: a half-truncated JPEG used to pass --strict (libjpeg only printed "Premature
// end of JPEG file", without the file's name, and filled 45% of the frame flat).
TEST(Reliability, StrictRefusesATruncatedJpegNamingIt) {
  const auto seq = make_sequence("truncated", 4, {160, 120}, "jpg");
  const auto victim = seq / "frame_000003.jpg";
  fs::resize_file(victim, fs::file_size(victim) / 2);
  const auto out = test::scratch("cli_reliability/truncated_out");
  auto r = capture(cli() + " track " + seq.string() + " -o " + out.string() + " --no-video --quiet --strict");
  EXPECT_EQ(r.status, 1) << r.text;
  EXPECT_NE(r.text.find("frame_000003.jpg"), std::string::npos) << r.text;
  EXPECT_NE(r.text.find("truncated"), std::string::npos) << r.text;
  r = capture(cli() + " track " + seq.string() + " -o " + out.string() + " --no-video --quiet");
  EXPECT_EQ(r.status, 0) << r.text;
  EXPECT_NE(r.text.find("frame_000003.jpg"), std::string::npos) << "warned, naming the file: " << r.text;
}

// Reproduction 12, the smaller ones.
TEST(Reliability, GroundTruthWithAByteOrderMarkIsRead) {
  const auto dir = test::scratch("cli_reliability/bom");
  write_file(dir / "gt.txt", "\xEF\xBB\xBF" "1,1,10,10,20,20,1,1,1\n2,1,12,10,20,20,1,1,1\n");
  const auto rows = read_mot(dir / "gt.txt");
  ASSERT_EQ(rows.size(), 2u);
  EXPECT_EQ(rows[0].frame, 1);
}

TEST(Reliability, AnEmptyGroundTruthIsWarnedAbout) {
  const auto dir = test::scratch("cli_reliability/empty_gt");
  write_file(dir / "gt.txt", "");
  write_file(dir / "tracks.txt", "1,1,10,10,20,20,1,-1,-1,-1\n");
  const auto r = capture(cli() + " eval --gt " + (dir / "gt.txt").string() + " --tracks " + (dir / "tracks.txt").string());
  EXPECT_NE(r.text.find("no ground-truth rows"), std::string::npos) << r.text;
}

TEST(Reliability, AHugeFrameRangeIsClippedToTheData) {
  const auto dir = test::scratch("cli_reliability/eval_range");
  write_file(dir / "gt.txt", "1,1,10,10,20,20,1,1,1\n2,1,12,10,20,20,1,1,1\n");
  write_file(dir / "tracks.txt", "1,1,10,10,20,20,1,-1,-1,-1\n");
  // 2 GB of frame numbers and std::bad_alloc before; now the range ends at the last frame.
  // The limit makes the old allocation fail; the sanitizers' runtimes cannot start under it.
  const std::string limit = test::kSanitized ? "" : "ulimit -v 4000000; ";
  const auto r = capture("bash -c '" + limit + cli() + " eval --gt " + (dir / "gt.txt").string() +
                         " --tracks " + (dir / "tracks.txt").string() + " --frames 1-1999999999'");
  EXPECT_EQ(r.status, 0) << r.text;
  EXPECT_NE(r.text.find("2 frames scored"), std::string::npos) << r.text;
}

TEST(Reliability, DuplicateFrameRowsInAnEgoCsvAreRefused) {
  const auto dir = test::scratch("cli_reliability/ego_dup");
  const auto seq = make_sequence("ego_dup_seq", 3);
  const auto r = capture(cli() + " track " + seq.string() + " --no-video --quiet --ego " + (dir / "ego.csv").string());
  ASSERT_EQ(r.status, 0) << r.text;
  ASSERT_EQ(read_ego_csv(dir / "ego.csv").size(), 2u);
  std::string text = read_file(dir / "ego.csv");
  const auto last = text.rfind('\n', text.size() - 2);
  text += text.substr(last + 1);  // the last row again
  write_file(dir / "ego.csv", text);
  EXPECT_THROW((void)read_ego_csv(dir / "ego.csv"), InputError);
}

// Reproduction 12: OpenCV's backends printed their probes (GStreamer's warnings and an OpenCV
// exception trace, FFmpeg's "moov atom not found") before our one-line error.
TEST(Reliability, AnUnplayableVideoGivesOneLineNamingIt) {
  const auto dir = test::scratch("cli_reliability/unplayable");
  write_file(dir / "text.mp4", "not a video\n");
  cv::RNG rng(12);
  std::string noise(3000, '\0');
  for (char& c : noise) c = static_cast<char>(rng.uniform(0, 256));
  write_file(dir / "noise.avi", noise);
  for (const char* name : {"text.mp4", "noise.avi"}) {
    // OpenCV's backend probe leaks from a module it unloads again, which no LeakSanitizer
    // suppression can name (tests/lsan.supp); the variable means nothing outside the ASan build.
    const auto r = capture("ASAN_OPTIONS=detect_leaks=0 " + cli() + " track " + (dir / name).string() + " -o " +
                           (dir / "out").string() + " --quiet");
    EXPECT_EQ(r.status, 1) << r.text;
    EXPECT_EQ(r.text, "egotrack: error: " + (dir / name).string() + ": cannot open video (not a video, or no decoder for it)\n");
  }
}

// Reproduction 12: intrinsics for another frame size were accepted silently when their principal
// point happened to fall inside the frames (issue 14's check catches only the ones outside).
TEST(Reliability, IntrinsicsForAnotherFrameSizeAreRefused) {
  const auto seq = make_sequence("intrinsics_size", 3);
  const auto dir = test::scratch("cli_reliability/intrinsics_size_files");
  // Written by write_intrinsics for a 640x480 camera; cx, cy lie inside the 160x120 frames too.
  write_file(dir / "K.yaml",
             "%YAML:1.0\n---\nK: !!opencv-matrix\n   rows: 3\n   cols: 3\n   dt: d\n"
             "   data: [ 500., 0., 100., 0., 500., 80., 0., 0., 1. ]\nwidth: 640\nheight: 480\n");
  const auto r = capture(cli() + " track " + seq.string() + " -o " + (dir / "out").string() +
                         " --no-video --quiet --estimator epipolar --intrinsics " + (dir / "K.yaml").string());
  EXPECT_EQ(r.status, 1) << r.text;
  EXPECT_NE(r.text.find("the intrinsics are for 640x480 frames, these are 160x120"), std::string::npos) << r.text;
}

// Reproduction 7, the video half: a video that ends before its header's frame count.
TEST(Reliability, AVideoThatEndsEarlyFailsUnderStrictAndWarnsOtherwise) {
  const auto dir = test::scratch("cli_reliability/short_video");
  const auto file = dir / "clip.avi";
  {
    cv::VideoWriter w(file.string(), cv::CAP_OPENCV_MJPEG, cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), 10.0,
                      cv::Size(160, 120), true);
    ASSERT_TRUE(w.isOpened());
    cv::RNG rng(7);
    cv::Mat frame(120, 160, CV_8UC3);
    for (int i = 0; i < 20; ++i) {
      rng.fill(frame, cv::RNG::UNIFORM, 0, 256);
      w.write(frame);
    }
  }
  // Cut the file after about a third of its frames: the header still says 20.
  fs::resize_file(file, fs::file_size(file) * 35 / 100);
  auto count = [&](bool strict, std::vector<std::string>& warnings) {
    FrameSequenceOptions o;
    o.strict = strict;
    FrameSequence seq(file, o);
    seq.set_warning_handler([&](const std::string& w) { warnings.push_back(w); });
    int n = 0;
    while (seq.next()) ++n;
    return n;
  };
  std::vector<std::string> warnings;
  const int n = count(false, warnings);
  ASSERT_GT(n, 0);
  ASSERT_LT(n, 20);
  ASSERT_EQ(warnings.size(), 1u);
  EXPECT_NE(warnings[0].find("its header said 20"), std::string::npos) << warnings[0];
  EXPECT_THROW(count(true, warnings), InputError);
}
