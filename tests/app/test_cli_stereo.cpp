// egotrack track --right --stereo-calib (seed 002's residual-flow path), egotrack synth --stereo
// ground truth, and egotrack stereo-eval, through the command-line program.
#include <filesystem>
#include <fstream>
#include <string>

#include <fmt/format.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "egotrack/io/calibration.hpp"
#include "egotrack/io/ground_truth.hpp"
#include "egotrack/io/mot.hpp"
#include "egotrack/stereo/disparity.hpp"
#include "test_support.hpp"

namespace egotrack {
namespace {

namespace fs = std::filesystem;

std::string q(const fs::path& p) {
  // (fmt rather than "'" + s + "'": g++ 12 warns a false -Wrestrict on the latter.)
  return fmt::format("'{}'", p.string());
}

/// A small stereo scene written once per test process, into the running test's own folder:
/// ctest runs the tests of this file as parallel processes, which must not share one.
const fs::path& stereo_scene() {
  static const fs::path dir = [] {
    const std::string test = ::testing::UnitTest::GetInstance()->current_test_info()->name();
    const fs::path d = test::scratch("cli_stereo_scene/" + test) / "scene";
    const int rc = test::run(test::cli().string() + " --quiet synth " + q(d) +
                             " --scene 3d --stereo --frames 6 --size 320x240 --baseline 0.3 --seed 3 > /dev/null");
    EXPECT_EQ(rc, 0);
    return d;
  }();
  return dir;
}

TEST(CliStereo, SynthWritesTrueDisparityAndCalibration) {
  if (test::cli().empty()) GTEST_SKIP() << "egotrack program not built";
  const fs::path& d = stereo_scene();
  ASSERT_TRUE(fs::exists(d / "right" / "frame_000006.png"));
  ASSERT_TRUE(fs::exists(d / "disparity" / "frame_000006.png"));
  const StereoCalib calib = read_stereo_calib(d / "calib.yaml");
  EXPECT_DOUBLE_EQ(calib.baseline, 0.3);
  EXPECT_EQ(calib.image_size, cv::Size(320, 240));
  const cv::Mat disparity = read_disparity_png(d / "disparity" / "frame_000001.png");
  ASSERT_EQ(disparity.size(), cv::Size(320, 240));
  // The ground at the bottom row lies at depth f * h / (y - cy): its disparity is B * (y - cy) / h.
  const double expected = calib.baseline * (239 - calib.K(1, 2)) / 1.5;
  EXPECT_NEAR(disparity.at<float>(239, 160), expected, 0.05) << "bottom row (ground) disparity";
}

TEST(CliStereo, TrackWithResidualFlowWritesTracksBoxesAndMotion) {
  if (test::cli().empty()) GTEST_SKIP() << "egotrack program not built";
  const fs::path& d = stereo_scene();
  const fs::path out = test::scratch("cli_stereo_track");
  const auto r = test::capture(test::cli().string() + " --quiet track " + q(d) + " --right " + q(d / "right") +
                               " --stereo-calib " + q(d / "calib.yaml") + " -o " + q(out) + " --no-video");
  ASSERT_EQ(r.status, 0) << r.text;
  for (const char* f : {"tracks.txt", "stereo_boxes.txt", "stereo_motion.csv", "summary.json", "ego.csv"}) {
    EXPECT_TRUE(fs::exists(out / f)) << f;
  }
  std::ifstream summary_in(out / "summary.json");
  const auto summary = nlohmann::json::parse(summary_in);
  EXPECT_EQ(summary["evidence"], "residual-flow");
  EXPECT_TRUE(summary["stages"].contains("stereo_disparity"));
  EXPECT_EQ(summary["ego_failures"], 0);
  // One odometry row per frame after the first, all ok, moving forward about 0.4 m per frame.
  std::ifstream motion(out / "stereo_motion.csv");
  std::string line;
  std::getline(motion, line);
  EXPECT_EQ(line.rfind("frame,ok,vx,vy,vz", 0), 0u) << line;
  int rows = 0;
  while (std::getline(motion, line)) {
    int frame = 0, ok = 0;
    double vx = 0, vy = 0, vz = 0;
    ASSERT_EQ(std::sscanf(line.c_str(), "%d,%d,%lf,%lf,%lf", &frame, &ok, &vx, &vy, &vz), 5) << line;
    EXPECT_EQ(ok, 1) << line;
    EXPECT_NEAR(vz, 0.4, 0.04) << line;
    ++rows;
  }
  EXPECT_EQ(rows, 5);
  // Seed 002's boxes: MOTChallenge rows with id -1, scored by egotrack eval.
  const auto boxes = read_mot(out / "stereo_boxes.txt");
  ASSERT_FALSE(boxes.empty());
  for (const auto& b : boxes) EXPECT_EQ(b.id, -1);
  const auto eval = test::capture(test::cli().string() + " eval --gt " + q(d / "gt.txt") + " --boxes " +
                                  q(out / "stereo_boxes.txt"));
  EXPECT_EQ(eval.status, 0) << eval.text;
}

/// Runs track with the given extra arguments; expects failure and returns the message.
std::string failing_track(const std::string& args) {
  const auto r = test::capture(test::cli().string() + " --quiet track " + args + " --no-video -o " +
                               q(test::binary_dir() / "test-scratch" / "cli_stereo_fail"));
  EXPECT_NE(r.status, 0) << r.text;
  EXPECT_NE(r.text.find("egotrack: error:"), std::string::npos) << r.text;
  return r.text;
}

TEST(CliStereo, MissingOrUnparsableCalibrationNamesTheFile) {
  if (test::cli().empty()) GTEST_SKIP() << "egotrack program not built";
  const fs::path& d = stereo_scene();
  const fs::path dir = test::scratch("cli_stereo_calib");
  std::string msg = failing_track(q(d) + " --right " + q(d / "right") + " --stereo-calib " + q(dir / "none.yaml"));
  EXPECT_NE(msg.find((dir / "none.yaml").string()), std::string::npos) << msg;
  std::ofstream(dir / "bad.yaml") << "%YAML:1.0\n---\nK: [1, 2\n";
  msg = failing_track(q(d) + " --right " + q(d / "right") + " --stereo-calib " + q(dir / "bad.yaml"));
  EXPECT_NE(msg.find((dir / "bad.yaml").string()), std::string::npos) << msg;
  EXPECT_NE(msg.find("parse"), std::string::npos) << msg;
  // Calibration for another image size.
  StereoCalib other = read_stereo_calib(d / "calib.yaml");
  other.image_size = cv::Size(640, 480);
  write_stereo_calib(other, dir / "other.yaml");
  msg = failing_track(q(d) + " --right " + q(d / "right") + " --stereo-calib " + q(dir / "other.yaml"));
  EXPECT_NE(msg.find("calibration"), std::string::npos) << msg;
}

TEST(CliStereo, LeftAndRightOfDifferentCountsOrSizesAreErrors) {
  if (test::cli().empty()) GTEST_SKIP() << "egotrack program not built";
  const fs::path& d = stereo_scene();
  const fs::path dir = test::scratch("cli_stereo_right");
  // One right frame fewer.
  fs::create_directories(dir / "short");
  for (int i = 1; i <= 5; ++i) {
    const std::string name = fmt::format("frame_{:06d}.png", i);
    fs::copy_file(d / "right" / name, dir / "short" / name);
  }
  std::string msg = failing_track(q(d) + " --right " + q(dir / "short") + " --stereo-calib " + q(d / "calib.yaml"));
  EXPECT_NE(msg.find("5 right frames"), std::string::npos) << msg;
  EXPECT_NE(msg.find((dir / "short").string()), std::string::npos) << msg;
  // Right frames of another size.
  fs::create_directories(dir / "small");
  for (int i = 1; i <= 6; ++i) {
    const std::string name = fmt::format("frame_{:06d}.png", i);
    cv::Mat image = cv::imread((d / "right" / name).string());
    cv::resize(image, image, cv::Size(300, 220));
    cv::imwrite((dir / "small" / name).string(), image);
  }
  msg = failing_track(q(d) + " --right " + q(dir / "small") + " --stereo-calib " + q(d / "calib.yaml"));
  EXPECT_NE(msg.find("300x220"), std::string::npos) << msg;
  EXPECT_NE(msg.find("small"), std::string::npos) << msg;
  // A right folder that does not exist.
  msg = failing_track(q(d) + " --right " + q(dir / "nowhere") + " --stereo-calib " + q(d / "calib.yaml"));
  EXPECT_NE(msg.find("nowhere"), std::string::npos) << msg;
}

TEST(CliStereo, EvidenceOptionNeedsBothStereoInputs) {
  if (test::cli().empty()) GTEST_SKIP() << "egotrack program not built";
  const fs::path& d = stereo_scene();
  std::string msg = failing_track(q(d) + " --evidence residual-flow");
  EXPECT_NE(msg.find("--right"), std::string::npos) << msg;
  msg = failing_track(q(d) + " --right " + q(d / "right"));
  EXPECT_NE(msg.find("--stereo-calib"), std::string::npos) << msg;
  msg = failing_track(q(d) + " --right " + q(d / "right") + " --stereo-calib " + q(d / "calib.yaml") +
                      " --evidence difference");
  EXPECT_NE(msg.find("--evidence residual-flow"), std::string::npos) << msg;
  msg = failing_track(q(d) + " --evidence optical");
  EXPECT_NE(msg.find("optical"), std::string::npos) << msg;
}

TEST(CliStereo, StereoEvalReportsEveryStage) {
  if (test::cli().empty()) GTEST_SKIP() << "egotrack program not built";
  const fs::path& d = stereo_scene();
  const auto r = test::capture(test::cli().string() + " stereo-eval " + q(d) + " --json");
  ASSERT_EQ(r.status, 0) << r.text;
  const auto j = nlohmann::json::parse(r.text);
  EXPECT_EQ(j["frames"], 6);
  EXPECT_LT(j["disparity"]["mean_abs"].get<double>(), 1.0);
  EXPECT_EQ(j["odometry"]["ok"], 5);
  EXPECT_LT(j["odometry"]["translation_error"]["median"].get<double>(), 0.04);
  EXPECT_GT(j["evidence"]["mean_objects"].get<double>(), 5 * j["evidence"]["mean_background"].get<double>());
  EXPECT_GT(j["ms"]["total"].get<double>(), 0.0);
}

}  // namespace
}  // namespace egotrack
