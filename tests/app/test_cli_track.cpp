// The `egotrack track` command end to end: outputs, video, dataset roots, determinism across
// thread counts, interruption, and every kind of bad input (one-line error, non-zero exit).
#include <gtest/gtest.h>

#include <csignal>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <thread>

#include <sys/wait.h>
#include <unistd.h>

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>

#include "egotrack/io/ego_csv.hpp"
#include "egotrack/io/mot.hpp"
#include "egotrack/synthetic/planar_scene.hpp"
#include "test_support.hpp"

using namespace egotrack;
namespace fs = std::filesystem;

namespace {

using test::capture;

std::string cli() { return test::cli().string(); }

fs::path make_sequence(const std::string& name, int frames, cv::Size size = {160, 120}, unsigned seed = 5,
                       int objects = 2) {
  const auto dir = test::scratch("cli_track/" + name);
  SynthConfig c;
  c.frames = frames;
  c.size = size;
  c.seed = seed;
  c.objects = objects;
  c.camera = CameraMotion::Pan;
  write_synthetic(generate_synthetic(c), dir);
  return dir;
}

std::string read_file(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

int video_frames(const fs::path& p, cv::Size* size = nullptr) {
  cv::VideoCapture cap(p.string());
  if (!cap.isOpened()) return -1;
  int n = 0;
  cv::Mat frame;
  while (cap.read(frame)) {
    if (size) *size = frame.size();
    ++n;
  }
  return n;
}

}  // namespace

TEST(CliTrack, DefaultOutputsAndVideo) {
  const auto seq = make_sequence("default", 12);
  const auto out = test::scratch("cli_track/default_out");
  auto r = capture(cli() + " track " + seq.string() + " -o " + out.string() + " --quiet");
  ASSERT_EQ(r.status, 0) << r.text;
  for (const char* f : {"overlay.mp4", "tracks.txt", "tracks.jsonl", "ego.csv", "summary.json"}) {
    EXPECT_TRUE(fs::exists(out / f)) << f;
  }
  cv::Size size;
  EXPECT_EQ(video_frames(out / "overlay.mp4", &size), 12);
  const auto summary = nlohmann::json::parse(read_file(out / "summary.json"));
  EXPECT_EQ(summary["frames"], 12);
  EXPECT_FALSE(summary["interrupted"].get<bool>());
  EXPECT_TRUE(summary["config"].contains("filter"));
  // ego.csv: a header and one row per frame from the second on.
  EXPECT_EQ(read_ego_csv(out / "ego.csv").size(), 11U);
  // tracks.jsonl: one object per frame.
  std::ifstream jsonl(out / "tracks.jsonl");
  int lines = 0;
  for (std::string line; std::getline(jsonl, line); ++lines) EXPECT_TRUE(nlohmann::json::accept(line)) << line;
  EXPECT_EQ(lines, 12);

  // --panels: three panels side by side, same height.
  const auto out3 = test::scratch("cli_track/panels_out");
  r = capture(cli() + " track " + seq.string() + " -o " + out3.string() + " --quiet --panels");
  ASSERT_EQ(r.status, 0) << r.text;
  cv::Size size3;
  EXPECT_EQ(video_frames(out3 / "overlay.mp4", &size3), 12);
  EXPECT_EQ(size3.height, size.height);
  EXPECT_NEAR(size3.width, 3 * size.width, 8);  // panel separators may add a few pixels
  EXPECT_GT(size3.width, 2 * size.width);
}

TEST(CliTrack, ExplicitFlagWritesOnlyThatFile) {
  const auto seq = make_sequence("explicit", 6);
  const auto dir = test::scratch("cli_track/explicit_out");
  const auto ego = dir / "only_ego.csv";
  auto r = capture("cd " + dir.string() + " && " + cli() + " track " + seq.string() + " --ego " + ego.string() +
                   " --quiet");
  ASSERT_EQ(r.status, 0) << r.text;
  EXPECT_TRUE(fs::exists(ego));
  EXPECT_FALSE(fs::exists(dir / "out")) << "no default folder when only explicit files are asked for";
}

TEST(CliTrack, DatasetRootGivesOneFolderPerSequenceAndACombinedSummary) {
  const auto root = test::scratch("cli_track/dataset");
  for (const char* name : {"seq_a", "seq_b"}) {
    SynthConfig c;
    c.frames = 5;
    c.size = {128, 96};
    c.objects = 1;
    write_synthetic(generate_synthetic(c), root / name);
  }
  std::ofstream(root / "notes.txt") << "not a sequence\n";
  fs::create_directories(root / ".hidden");
  const auto out = test::scratch("cli_track/dataset_out");
  const auto r = capture(cli() + " track " + root.string() + " -o " + out.string() + " --no-video --quiet");
  ASSERT_EQ(r.status, 0) << r.text;
  EXPECT_TRUE(fs::exists(out / "seq_a" / "tracks.txt"));
  EXPECT_TRUE(fs::exists(out / "seq_b" / "tracks.txt"));
  EXPECT_FALSE(fs::exists(out / ".hidden"));
  const auto summary = nlohmann::json::parse(read_file(out / "summary.json"));
  ASSERT_EQ(summary["sequences"].size(), 2U);
  EXPECT_EQ(summary["frames"], 10);
  EXPECT_NE(r.text.find("seq_a"), std::string::npos);
  EXPECT_NE(r.text.find("seq_b"), std::string::npos);
}

TEST(CliTrack, SameSeedGivesIdenticalTracksOnOneAndTwoThreads) {
  const auto seq = make_sequence("threads", 30, {320, 240}, 9, 3);
  const auto out = test::scratch("cli_track/threads_out");
  std::string tracks[2];
  for (int threads = 1; threads <= 2; ++threads) {
    const auto file = out / ("tracks_" + std::to_string(threads) + ".txt");
    const auto r = capture(cli() + " track " + seq.string() + " --tracks " + file.string() + " --seed 7 --threads " +
                           std::to_string(threads) + " --quiet");
    ASSERT_EQ(r.status, 0) << r.text;
    tracks[threads - 1] = read_file(file);
  }
  EXPECT_FALSE(tracks[0].empty());
  EXPECT_EQ(tracks[0], tracks[1]);
}

TEST(CliTrack, InterruptKeepsAPlayableVideoAndCompleteTracks) {
  const auto seq = make_sequence("interrupt", 240, {320, 240}, 4, 3);
  const auto out = test::scratch("cli_track/interrupt_out");
  const pid_t pid = fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    const std::string in = seq.string(), o = out.string(), exe = cli();
    execl(exe.c_str(), exe.c_str(), "track", in.c_str(), "-o", o.c_str(), "--panels", "--quiet",
          static_cast<char*>(nullptr));
    _exit(127);
  }
  // Interrupt once some frames are done.
  const auto part = out / "tracks.jsonl.part";
  for (int i = 0; i < 600; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    if (fs::exists(part) && fs::file_size(part) > 2000) break;
  }
  kill(pid, SIGINT);
  int status = 0;
  waitpid(pid, &status, 0);
  ASSERT_TRUE(WIFEXITED(status)) << "the run must end by itself after SIGINT, not be killed";
  EXPECT_EQ(WEXITSTATUS(status), 130);
  // Partial outputs keep their part names (docs/reliability.md), complete and playable.
  const auto summary = nlohmann::json::parse(read_file(out / "summary.json.part"));
  const int done = summary["frames"].get<int>();
  EXPECT_TRUE(summary["interrupted"].get<bool>());
  EXPECT_GT(done, 0);
  EXPECT_LT(done, 240);
  EXPECT_EQ(video_frames(out / "overlay.part.mp4"), done);
  const auto rows = read_mot(out / "tracks.txt.part");  // parses: complete rows only
  for (const auto& row : rows) EXPECT_LE(row.frame, done);
  EXPECT_EQ(read_ego_csv(out / "ego.csv.part").size(), static_cast<std::size_t>(done - 1));
  EXPECT_FALSE(fs::exists(out / "summary.json"));
  EXPECT_FALSE(fs::exists(out / "overlay.mp4"));
}

// ---- bad input: a one-line error naming the file and the problem, non-zero exit ----

// --resize processes smaller frames, but tracks.txt is in the input's pixels: scored against the
// sample's full-size ground truth, the boxes still overlap it (unscaled they would sit in the
// top-left quarter and match nothing).
TEST(CliTrack, ResizedRunWritesTracksInInputPixels) {
  const fs::path out = test::scratch("cli_track_resize");
  const fs::path sample = test::sample_dir();
  auto r = capture(cli() + " track " + sample.string() + " --resize 160x120 --no-video --quiet -o " + out.string());
  ASSERT_EQ(r.status, 0) << r.text;
  r = capture(cli() + " eval --gt " + (sample / "gt.txt").string() + " --tracks " + (out / "tracks.txt").string() +
              " --json");
  ASSERT_EQ(r.status, 0) << r.text;
  const auto j = nlohmann::json::parse(r.text);
  EXPECT_GE(j["detection"]["recall"].get<double>(), 0.5);
  EXPECT_GE(j["detection"]["mean_iou"].get<double>(), 0.6);
  // The JSON lines agree with tracks.txt.
  std::ifstream lines(out / "tracks.jsonl");
  std::string line;
  double max_right = 0;
  while (std::getline(lines, line)) {
    const auto frame = nlohmann::json::parse(line);
    for (const auto& t : frame["tracks"]) {
      max_right = std::max(max_right, t["box"][0].get<double>() + t["box"][2].get<double>());
    }
  }
  EXPECT_GT(max_right, 160.0);
}

TEST(CliTrackErrors, MissingFolder) {
  const auto r = capture(cli() + " track /nonexistent/frames --quiet");
  EXPECT_NE(r.status, 0);
  EXPECT_NE(r.text.find("/nonexistent/frames"), std::string::npos) << r.text;
}

TEST(CliTrackErrors, EmptyFolder) {
  const auto dir = test::scratch("cli_track/empty");
  const auto r = capture(cli() + " track " + dir.string() + " --quiet");
  EXPECT_NE(r.status, 0);
  EXPECT_NE(r.text.find(dir.string()), std::string::npos) << r.text;
}

TEST(CliTrackErrors, OneImageOnly) {
  const auto dir = test::scratch("cli_track/one");
  cv::imwrite((dir / "frame_1.png").string(), cv::Mat(60, 80, CV_8UC3, cv::Scalar(80, 90, 100)));
  const auto r = capture(cli() + " track " + dir.string() + " --quiet -o " + (dir / "out").string());
  EXPECT_NE(r.status, 0);
  EXPECT_NE(r.text.find("two frames"), std::string::npos) << r.text;
}

TEST(CliTrackErrors, CorruptImageIsSkippedOrFatalWithStrict) {
  const auto seq = make_sequence("corrupt", 6);
  std::ofstream(seq / "frame_000003.png") << "this is not a png";
  const auto out = test::scratch("cli_track/corrupt_out");
  auto r = capture(cli() + " track " + seq.string() + " --no-video -o " + out.string());
  EXPECT_EQ(r.status, 0) << r.text;
  EXPECT_NE(r.text.find("frame_000003.png"), std::string::npos) << "warning names the file: " << r.text;
  r = capture(cli() + " track " + seq.string() + " --no-video --strict -o " + out.string());
  EXPECT_NE(r.status, 0);
  EXPECT_NE(r.text.find("frame_000003.png"), std::string::npos) << r.text;
}

TEST(CliTrackErrors, FramesOfChangingSize) {
  const auto seq = make_sequence("sizes", 5);
  cv::imwrite((seq / "frame_000004.png").string(), cv::Mat(50, 70, CV_8UC3, cv::Scalar(10, 20, 30)));
  const auto r = capture(cli() + " track " + seq.string() + " --no-video --quiet -o " + (seq / "out").string());
  EXPECT_NE(r.status, 0);
  EXPECT_NE(r.text.find("frame_000004.png"), std::string::npos) << r.text;
}

TEST(CliTrackErrors, UniformFramesGiveOkZeroRowsAndTheRunGoesOn) {
  const auto dir = test::scratch("cli_track/uniform");
  for (int i = 1; i <= 4; ++i) {
    cv::imwrite((dir / cv::format("f%d.png", i)).string(), cv::Mat(90, 120, CV_8UC3, cv::Scalar::all(128)));
  }
  const auto ego = dir / "ego.csv";
  const auto r = capture(cli() + " track " + dir.string() + " --ego " + ego.string() + " --quiet");
  ASSERT_EQ(r.status, 0) << r.text;
  const auto rows = read_ego_csv(ego);
  ASSERT_EQ(rows.size(), 3U);
  for (const auto& row : rows) EXPECT_FALSE(row.ok);
}

TEST(CliTrackErrors, VideoThatCannotBeOpened) {
  const auto dir = test::scratch("cli_track/badvideo");
  const auto video = dir / "broken.mp4";
  std::ofstream(video) << "not a video at all";
  const auto r = capture(cli() + " track " + video.string() + " --quiet -o " + (dir / "out").string());
  EXPECT_NE(r.status, 0);
  EXPECT_NE(r.text.find("broken.mp4"), std::string::npos) << r.text;
}

TEST(CliTrackErrors, UnknownOptionValueNamesIt) {
  const auto seq = make_sequence("badopt", 3);
  // (arguments, what the message must name)
  const std::vector<std::pair<std::string, std::string>> cases{
      {"--estimator magic", "magic"},   {"--model cubic", "cubic"}, {"--features surf", "surf"},
      {"--particles 10", "--particles"}, {"--particles 900:100", "filter.n_min"},
      {"--resize 12", "--resize"},       {"--stride 0", "--stride"},  {"--stride -2", "--stride"},
      {"--fps 0", "--fps"},              {"--fps -5", "--fps"},       {"--fps abc", "--fps"}};
  for (const auto& [args, named] : cases) {
    const auto r = capture(cli() + " track " + seq.string() + " --quiet --no-video -o " + (seq / "out").string() +
                           " " + args);
    EXPECT_NE(r.status, 0) << args;
    EXPECT_NE(r.text.find(named), std::string::npos) << args << ": " << r.text;
    EXPECT_EQ(std::count(r.text.begin(), r.text.end(), '\n'), 1) << "one line: " << r.text;
  }
}

TEST(CliTrack, RenderSettingsFromTheConfigFileApply) {
  const auto seq = make_sequence("render_config", 4);
  const auto out = test::scratch("cli_track/render_config_out");
  std::ofstream(out / "cfg.yaml") << "render:\n  panels: true\n";
  auto r = capture(cli() + " track " + seq.string() + " -o " + (out / "a").string() + " --quiet");
  ASSERT_EQ(r.status, 0) << r.text;
  r = capture(cli() + " track " + seq.string() + " -o " + (out / "b").string() + " --quiet --config " +
              (out / "cfg.yaml").string());
  ASSERT_EQ(r.status, 0) << r.text;
  cv::Size plain, panels;
  EXPECT_EQ(video_frames(out / "a" / "overlay.mp4", &plain), 4);
  EXPECT_EQ(video_frames(out / "b" / "overlay.mp4", &panels), 4);
  EXPECT_GT(panels.width, 2 * plain.width) << "render.panels from the config file must reach the renderer";
}
