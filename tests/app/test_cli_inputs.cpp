// Where `egotrack track` reads from (issue 16): a dataset root in MOTChallenge's layout, its
// sequences split into shards whose union is the unsharded run byte for byte, shard summaries
// merged, a video played through the live path, ground truth found by `eval` from the
// layout, and bad inputs (a camera that cannot be opened, a URL that never answers, a
// malformed seqinfo.ini, --shard 3/2): one clear line and a non-zero exit.
#include <gtest/gtest.h>

#include <algorithm>
#include <fstream>

#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <nlohmann/json.hpp>
#include <opencv2/videoio.hpp>

#include "egotrack/synthetic/planar_scene.hpp"
#include "test_support.hpp"

using namespace egotrack;
namespace fs = std::filesystem;
using test::capture;
using test::read_file;

namespace {

std::string cli() { return test::cli().string(); }

SynthSequence synth(int frames, unsigned seed, cv::Size size = {128, 96}) {
  SynthConfig c;
  c.frames = frames;
  c.size = size;
  c.seed = seed;
  c.objects = 2;
  c.camera = CameraMotion::Pan;
  return generate_synthetic(c);
}

/// A MOTChallenge sequence folder (seqinfo.ini, img1/, gt/gt.txt) of a generated sequence.
void write_mot_sequence(const fs::path& dir, const std::string& name, int frames, unsigned seed) {
  write_synthetic(synth(frames, seed), dir / "img1");
  fs::create_directories(dir / "gt");
  fs::rename(dir / "img1" / "gt.txt", dir / "gt" / "gt.txt");
  std::ofstream(dir / "seqinfo.ini") << "[Sequence]\nname=" << name
                                      << "\nimDir=img1\nframeRate=7\nseqLength=" << frames
                                      << "\nimWidth=128\nimHeight=96\nimExt=.png\n";
}

/// Every output file of a run except summary.json (it holds timings), by path below `dir`.
std::map<std::string, std::string> outputs(const fs::path& dir) {
  std::map<std::string, std::string> out;
  for (const auto& e : fs::recursive_directory_iterator(dir)) {
    if (!e.is_regular_file()) continue;
    const std::string name = e.path().filename().string();
    if (name.rfind("summary", 0) == 0) continue;
    out[fs::relative(e.path(), dir).string()] = read_file(e.path());
  }
  return out;
}

int lines(const std::string& text) { return static_cast<int>(std::count(text.begin(), text.end(), '\n')); }

}  // namespace

TEST(CliInputs, MotRootShardsUnionEqualsTheUnshardedRun) {
  const auto base = test::scratch("cli_inputs/shard");
  const auto root = base / "MOT-train";
  for (int i = 0; i < 5; ++i)
    write_mot_sequence(root / ("seq-dir-" + std::to_string(i)), "SEQ-" + std::to_string(i), 6, 20u + i);

  auto r = capture(cli() + " -q track " + root.string() + " --no-video -o " + (base / "all").string());
  ASSERT_EQ(r.status, 0) << r.text;
  const auto all = outputs(base / "all");
  // Sequences are named by seqinfo.ini's name; each has its own folder of outputs.
  EXPECT_TRUE(all.count("SEQ-0/tracks.txt") == 1 && all.count("SEQ-4/tracks.txt") == 1) << r.text;
  const auto summary = nlohmann::json::parse(read_file(base / "all" / "summary.json"));
  ASSERT_EQ(summary["sequences"].size(), 5u);
  EXPECT_EQ(summary["sequences"][0]["layout"], "motchallenge");

  std::map<std::string, std::string> merged;
  std::string shard_summaries;
  for (int i = 0; i < 3; ++i) {
    const std::string shard = std::to_string(i) + "/3";
    r = capture(cli() + " -q track " + root.string() + " --no-video --shard " + shard + " -o " +
                (base / "shards").string());
    ASSERT_EQ(r.status, 0) << shard << ": " << r.text;
    shard_summaries += ' ';  // (not " " + path: GCC 12 warns falsely, -Wrestrict)
    shard_summaries += (base / "shards" / ("summary.shard-" + std::to_string(i) + "-of-3.json")).string();
  }
  merged = outputs(base / "shards");
  EXPECT_EQ(merged, all) << "the shards' outputs differ from the unsharded run's";

  r = capture(cli() + " summary merge" + shard_summaries + " -o " + (base / "merged.json").string());
  ASSERT_EQ(r.status, 0) << r.text;
  const auto m = nlohmann::json::parse(read_file(base / "merged.json"));
  ASSERT_EQ(m["sequences"].size(), 5u);
  EXPECT_EQ(m["frames"], summary["frames"]);
  for (std::size_t k = 0; k < 5; ++k) {
    EXPECT_EQ(m["sequences"][k]["sequence"], summary["sequences"][k]["sequence"]);
    EXPECT_EQ(m["sequences"][k]["tracks"], summary["sequences"][k]["tracks"]);
  }
}

TEST(CliInputs, EvalFindsMotGroundTruthFromTheSequenceFolder) {
  const auto base = test::scratch("cli_inputs/eval");
  write_mot_sequence(base / "SEQ", "SEQ", 6, 3);
  // A considered row and an ignore row (flag 0) in frame 1; tracks on both.
  std::ofstream(base / "SEQ" / "gt" / "gt.txt") << "1,1,10,10,20,20,1,1,1\n1,2,60,40,20,20,0,1,1\n";
  std::ofstream(base / "tracks.txt") << "1,7,10,10,20,20,1,-1,-1,-1\n1,8,60,40,20,20,1,-1,-1,-1\n";
  const auto r = capture(cli() + " eval --gt " + (base / "SEQ").string() + " --tracks " +
                         (base / "tracks.txt").string() + " --json");
  ASSERT_EQ(r.status, 0) << r.text;
  const auto j = nlohmann::json::parse(r.text);
  EXPECT_EQ(j["ignored_gt"], 1);
  EXPECT_EQ(j["ignored_results"], 1);
  EXPECT_EQ(j["detection"]["tp"], 1);
  EXPECT_EQ(j["detection"]["fp"], 0);
}

TEST(CliInputs, VideoThroughTheLivePathGivesTheFilesTracks) {
  const auto base = test::scratch("cli_inputs/live");
  const SynthSequence seq = synth(14, 9, {160, 120});
  const fs::path video = base / "clip.avi";
  {
    cv::VideoWriter w(video.string(), cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), 10.0, {160, 120});
    ASSERT_TRUE(w.isOpened());
    for (const auto& f : seq.frames) w.write(f.color);
  }
  auto r = capture(cli() + " -q track " + video.string() + " --no-video -o " + (base / "file").string());
  ASSERT_EQ(r.status, 0) << r.text;
  r = capture(cli() + " -q track " + video.string() + " --live --no-video -o " + (base / "live").string());
  ASSERT_EQ(r.status, 0) << r.text;
  const auto s = nlohmann::json::parse(read_file(base / "live" / "summary.json"));
  ASSERT_TRUE(s.contains("live")) << s.dump();
  EXPECT_EQ(s["dropped"], 0);
  EXPECT_EQ(s["live"]["captured"], 14);
  EXPECT_GT(s["live"]["latency_ms"]["max"].get<double>(), 0.0);
  const std::string tracks = read_file(base / "file" / "tracks.txt");
  EXPECT_FALSE(tracks.empty());
  EXPECT_EQ(read_file(base / "live" / "tracks.txt"), tracks);
  EXPECT_EQ(read_file(base / "live" / "ego.csv"), read_file(base / "file" / "ego.csv"));
}

TEST(CliInputs, SlowProcessingReportsDrops) {
  // 640x480 at 200 frames/s: 5 ms per frame, less than a frame takes here, so frames drop.
  const auto base = test::scratch("cli_inputs/drops");
  const SynthSequence seq = synth(40, 2, {640, 480});
  const fs::path video = base / "fast.avi";
  {
    cv::VideoWriter w(video.string(), cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), 200.0, {640, 480});
    ASSERT_TRUE(w.isOpened());
    for (const auto& f : seq.frames) w.write(f.color);
  }
  const auto r = capture(cli() + " -q track " + video.string() + " --live --no-video -o " + (base / "out").string());
  ASSERT_EQ(r.status, 0) << r.text;
  const auto s = nlohmann::json::parse(read_file(base / "out" / "summary.json"));
  EXPECT_GT(s["dropped"].get<long long>(), 0);
  EXPECT_EQ(s["live"]["captured"], 40);
  EXPECT_EQ(s["frames"].get<long long>() + s["dropped"].get<long long>(), 40);
  EXPECT_NE(r.text.find("dropped"), std::string::npos) << r.text;
}

TEST(CliInputsErrors, OneClearLineAndNonZeroExit) {
  const auto base = test::scratch("cli_inputs/errors");
  write_mot_sequence(base / "root" / "A", "A", 3, 1);
  write_mot_sequence(base / "root" / "B", "B", 3, 2);
  write_mot_sequence(base / "bad", "bad", 3, 1);
  std::ofstream(base / "bad" / "seqinfo.ini") << "[Sequence]\nname=bad\nframeRate=ten\nimWidth=128\nimHeight=96\n";

  const int server = ::socket(AF_INET, SOCK_STREAM, 0);
  ASSERT_GE(server, 0);
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  ASSERT_EQ(::bind(server, reinterpret_cast<sockaddr*>(&addr), sizeof addr), 0);
  ASSERT_EQ(::listen(server, 4), 0);
  socklen_t len = sizeof addr;
  ASSERT_EQ(::getsockname(server, reinterpret_cast<sockaddr*>(&addr), &len), 0);
  const std::string url = "http://127.0.0.1:" + std::to_string(ntohs(addr.sin_port)) + "/video";

  const std::string out = " --no-video -o " + (base / "out").string();
  // (arguments, what the one line must say)
  const std::vector<std::pair<std::string, std::string>> cases{
      {"--camera /dev/video97", "/dev/video97: cannot open device"},
      {"--camera 97", "97: cannot open camera"},
      {url + " --timeout 1", url + ": url did not open within 1 s"},
      {(base / "bad").string(), "seqinfo.ini:3: "},
      {(base / "root").string() + " --shard 3/2", "--shard (3/2) must be I/N with 0 <= I < N"},
      {(base / "root").string() + " --shard 1", "--shard (1)"},
      {(base / "root" / "A").string() + " --shard 0/2", "--shard takes a dataset root"},
  };
  for (const auto& [args, says] : cases) {
    // OpenCV's camera probe leaks from a backend module it unloads again, which no LeakSanitizer
    // suppression can name (tests/lsan.supp); the variable means nothing outside the ASan build.
    const std::string env = args.rfind("--camera", 0) == 0 ? "ASAN_OPTIONS=detect_leaks=0 " : "";
    const auto r = capture(env + cli() + " -q track " + args + out);
    EXPECT_NE(r.status, 0) << args;
    EXPECT_NE(r.text.find("egotrack: error: " + std::string()), std::string::npos) << args << ": " << r.text;
    EXPECT_NE(r.text.find(says), std::string::npos) << args << ": " << r.text;
    EXPECT_EQ(lines(r.text), 1) << args << ": one line: " << r.text;
  }
  ::close(server);
}
