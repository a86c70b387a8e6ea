// `egotrack track --estimator epipolar --imu --intrinsics` end to end (issue 7: the particle
// filter and tracks run on top of the epipolar estimator unchanged): a small 3-D scene made by
// `egotrack synth --scene 3d`, tracked with its IMU log and intrinsics; and bad IMU logs and
// intrinsics files through the CLI, whose one-line errors name the file and the line.
#include <gtest/gtest.h>

#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "egotrack/io/ego_csv.hpp"
#include "egotrack/io/mot.hpp"
#include "test_support.hpp"

using namespace egotrack;
namespace fs = std::filesystem;

namespace {

using test::capture;

std::string cli() { return test::cli().string(); }

std::string read_file(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::vector<std::string> lines_of(const std::string& text) {
  std::vector<std::string> out;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) out.push_back(line);
  return out;
}

void write_file(const fs::path& p, const std::string& text) {
  std::ofstream out(p, std::ios::binary);
  out << text;
}

/// A 3-D scene of 8 frames at 320x240 (forward path, seed 3), written by `egotrack synth`
/// into the test's own scratch folder (ctest may run the tests of this file in parallel).
fs::path make_scene(const std::string& test_name) {
  const auto d = test::scratch("cli_epipolar/" + test_name + "/scene");
  const auto r = capture(cli() + " -q synth " + d.string() + " --scene 3d --path forward --size 320x240 --frames 8 --seed 3");
  EXPECT_EQ(r.status, 0) << r.text;
  return d;
}

/// `track` with the epipolar estimator on the scene and the given IMU log / intrinsics.
test::Output track(const fs::path& scene, const fs::path& out, const fs::path& imu, const fs::path& intrinsics) {
  return capture(cli() + " -q track " + scene.string() + " -o " + out.string() +
                 " --no-video --estimator epipolar --imu " + imu.string() + " --intrinsics " + intrinsics.string());
}

/// The one line the CLI printed for a failed run: non-zero exit, "egotrack: error: ...".
void expect_one_line_error(const test::Output& r, const std::string& must_contain) {
  EXPECT_NE(r.status, 0) << r.text;
  const auto lines = lines_of(r.text);
  ASSERT_EQ(lines.size(), 1u) << r.text;
  EXPECT_EQ(lines[0].rfind("egotrack: error: ", 0), 0u) << r.text;
  EXPECT_NE(lines[0].find(must_contain), std::string::npos) << "expected '" << must_contain << "' in: " << r.text;
}

}  // namespace

TEST(CliEpipolar, TracksA3dSceneWithImuAndIntrinsics) {
  if (test::cli().empty()) GTEST_SKIP() << "the egotrack program is not built";
  const auto scene = make_scene("track");
  ASSERT_TRUE(fs::exists(scene / "imu.csv"));
  ASSERT_TRUE(fs::exists(scene / "K.yaml"));
  const auto out = test::scratch("cli_epipolar/track/out");
  const auto r = track(scene, out, scene / "imu.csv", scene / "K.yaml");
  ASSERT_EQ(r.status, 0) << r.text;
  for (const char* f : {"tracks.txt", "tracks.jsonl", "ego.csv", "summary.json"}) {
    EXPECT_TRUE(fs::exists(out / f)) << f;
  }
  const auto summary = nlohmann::json::parse(read_file(out / "summary.json"));
  EXPECT_EQ(summary["frames"], 8);
  EXPECT_EQ(summary["config"]["ego"]["kind"], "epipolar") << summary["config"].dump();
  // The epipolar estimator's warp on most frame pairs (its split found the background).
  const auto ego = read_ego_csv(out / "ego.csv");
  ASSERT_EQ(ego.size(), 7u);
  int ok = 0;
  for (const auto& e : ego) {
    ok += e.ok ? 1 : 0;
    if (!e.ok) continue;
    // The camera moves forward at 0.4 m a frame: the warp is not the identity.
    EXPECT_GT(cv::norm(e.warp.H_cur_prev - cv::Matx33d::eye()), 1e-3);
    EXPECT_GT(e.inliers, 15);
  }
  EXPECT_GE(ok, 6) << ok << " of 7 pairs ok";
  // The tracks file parses (the filter and the tracks ran on the estimator's evidence).
  EXPECT_NO_THROW((void)read_mot(out / "tracks.txt"));
}

TEST(CliEpipolar, BadImuLogNamesFileAndLine) {
  if (test::cli().empty()) GTEST_SKIP() << "the egotrack program is not built";
  const auto scene = make_scene("bad_imu");
  const auto dir = test::scratch("cli_epipolar/bad_imu/files");
  const auto good = lines_of(read_file(scene / "imu.csv"));
  ASSERT_GE(good.size(), 5u);  // header + a row per frame from the second on
  ASSERT_EQ(good[0].rfind("frame", 0), 0u) << good[0];

  // A row with a column missing: line 3 of the file.
  std::string text;
  for (std::size_t i = 0; i < good.size(); ++i) {
    text += i == 2 ? good[i].substr(0, good[i].rfind(',')) : good[i];
    text += '\n';
  }
  write_file(dir / "columns.csv", text);
  expect_one_line_error(track(scene, dir / "out1", dir / "columns.csv", scene / "K.yaml"),
                        (dir / "columns.csv").string() + ":3: 7 columns, expected 8");

  // A frame left out: row 3 (frame 3) is dropped, so line 3 holds frame 4.
  text.clear();
  for (std::size_t i = 0; i < good.size(); ++i) {
    if (i != 2) text += good[i] + '\n';
  }
  write_file(dir / "missing.csv", text);
  expect_one_line_error(track(scene, dir / "out2", dir / "missing.csv", scene / "K.yaml"),
                        (dir / "missing.csv").string() + ":3: frame 4 follows frame 2: missing frame 3");

  // No such file.
  expect_one_line_error(track(scene, dir / "out3", dir / "nothing.csv", scene / "K.yaml"), (dir / "nothing.csv").string());
  EXPECT_FALSE(fs::exists(dir / "out1" / "tracks.txt"));
}

TEST(CliEpipolar, BadIntrinsicsNameFileAndLine) {
  if (test::cli().empty()) GTEST_SKIP() << "the egotrack program is not built";
  const auto scene = make_scene("bad_k");
  const auto dir = test::scratch("cli_epipolar/bad_k/files");
  // YAML that does not parse: an unclosed sequence on line 4, which OpenCV's parser notices
  // on line 5.
  write_file(dir / "broken.yaml", "%YAML:1.0\n---\nK: !!opencv-matrix\n   rows: [3\n   cols: 3\n");
  expect_one_line_error(track(scene, dir / "out1", scene / "imu.csv", dir / "broken.yaml"),
                        (dir / "broken.yaml").string() + ":5: the intrinsics file does not parse");
  // A file that parses but holds no K.
  write_file(dir / "nok.yaml", "%YAML:1.0\n---\nwidth: 320\n");
  expect_one_line_error(track(scene, dir / "out2", scene / "imu.csv", dir / "nok.yaml"),
                        (dir / "nok.yaml").string() + ": no key 'K'");
  // The IMU needs the intrinsics (and the epipolar estimator); the intrinsics alone do not.
  expect_one_line_error(capture(cli() + " -q track " + scene.string() + " -o " + (dir / "out3").string() +
                                " --no-video --estimator epipolar --imu " + (scene / "imu.csv").string()),
                        "--imu needs --intrinsics (K turns its motion into F)");
  expect_one_line_error(capture(cli() + " -q track " + scene.string() + " -o " + (dir / "out5").string() +
                                " --no-video --intrinsics " + (scene / "K.yaml").string()),
                        "--intrinsics needs --estimator epipolar");
  expect_one_line_error(capture(cli() + " -q track " + scene.string() + " -o " + (dir / "out4").string() +
                                " --no-video --imu " + (scene / "imu.csv").string() + " --intrinsics " +
                                (scene / "K.yaml").string()),
                        "--imu needs --estimator epipolar");
}

TEST(CliEpipolar, IntrinsicsWithoutImuRunTheEssentialMatrixPath) {
  if (test::cli().empty()) GTEST_SKIP() << "the egotrack program is not built";
  const auto scene = make_scene("intrinsics_only");
  const auto out = test::scratch("cli_epipolar/intrinsics_only/out");
  const auto r = capture(cli() + " -q track " + scene.string() + " -o " + out.string() +
                         " --no-video --estimator epipolar --intrinsics " + (scene / "K.yaml").string());
  ASSERT_EQ(r.status, 0) << r.text;
  const auto ego = read_ego_csv(out / "ego.csv");
  ASSERT_EQ(ego.size(), 7u);
  int ok = 0;
  for (const auto& e : ego) ok += e.ok ? 1 : 0;
  EXPECT_GE(ok, 6) << ok << " of 7 pairs ok";
}

// The working size (working_width 640) does not apply to calibrated input: K is in the
// pixels of the frames it was calibrated for.
TEST(CliEpipolar, CalibratedInputWiderThanTheWorkingSizeRunsAtItsOwnSize) {
  if (test::cli().empty()) GTEST_SKIP() << "the egotrack program is not built";
  const auto d = test::scratch("cli_epipolar/wide_calibrated/scene");
  const auto made = capture(cli() + " -q synth " + d.string() + " --scene 3d --path forward --size 800x600 --frames 4 --seed 3");
  ASSERT_EQ(made.status, 0) << made.text;
  const auto out = test::scratch("cli_epipolar/wide_calibrated/out");
  const auto r = capture(cli() + " -q track " + d.string() + " -o " + out.string() +
                         " --no-video --estimator epipolar --intrinsics " + (d / "K.yaml").string());
  ASSERT_EQ(r.status, 0) << r.text;
  const auto summary = nlohmann::json::parse(read_file(out / "summary.json"));
  EXPECT_EQ(summary["working_size"], nlohmann::json::array({800, 600})) << summary.dump();
  EXPECT_DOUBLE_EQ(summary["pixel_scale"].get<double>(), 800.0 / 320.0);
}

TEST(CliEpipolar, IntrinsicsOfAnotherFrameSizeAreRefused) {
  if (test::cli().empty()) GTEST_SKIP() << "the egotrack program is not built";
  const auto scene = make_scene("wrong_size");
  const auto dir = test::scratch("cli_epipolar/wrong_size/files");
  // K of a 640x480 camera on the 320x240 frames: the principal point lies outside them.
  write_file(dir / "K640.yaml",
             "%YAML:1.0\n---\nK: !!opencv-matrix\n   rows: 3\n   cols: 3\n   dt: d\n"
             "   data: [ 500., 0., 419.5, 0., 500., 279.5, 0., 0., 1. ]\n");
  expect_one_line_error(capture(cli() + " -q track " + scene.string() + " -o " + (dir / "out").string() +
                                " --no-video --estimator epipolar --intrinsics " + (dir / "K640.yaml").string()),
                        "do not fit the 320x240 frames");
}
