// Particle precision end to end: `track --particles-out` and `eval --masks --particles` on a
// generated 3-D scene with masks, and their bad input (one clear line, non-zero exit).
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>

#include <nlohmann/json.hpp>

#include "test_support.hpp"

namespace {
namespace fs = std::filesystem;
using egotrack::test::capture;

std::string cli() { return egotrack::test::cli().string(); }

/// A small 3-D scene (frames and masks/) in `name`, made once per test binary run.
fs::path scene(const std::string& name, const std::string& size) {
  const fs::path dir = egotrack::test::scratch("cli_particles/" + name);
  const auto r = capture(cli() + " -q synth " + dir.string() + " --scene 3d --frames 12 --objects 2 --seed 3 --size " + size);
  EXPECT_EQ(r.status, 0) << r.text;
  return dir;
}

std::string first_line(const fs::path& p) {
  std::ifstream in(p);
  std::string line;
  std::getline(in, line);
  return line;
}

TEST(CliParticles, TrackWritesParticlesInInputPixelsAndEvalScoresThem) {
  const fs::path seq = scene("seq", "160x120");
  const fs::path out = seq.parent_path() / "out";
  // Processed at half size: the file is still in the input's pixels, so the full-size masks fit.
  auto r = capture(cli() + " -q track " + seq.string() + " --resize 80x60 --threads 1 --no-video --tracks " +
                   (out / "t.txt").string() + " --particles-out " + (out / "p.csv").string());
  ASSERT_EQ(r.status, 0) << r.text;
  EXPECT_EQ(first_line(out / "p.csv"), "# egotrack particles, frame size 160x120");
  r = capture(cli() + " -q eval --masks " + seq.string() + " --particles " + (out / "p.csv").string() +
              " --json --per-frame 2>/dev/null");
  ASSERT_EQ(r.status, 0) << r.text;
  const auto j = nlohmann::json::parse(r.text)["particle_precision"];
  EXPECT_EQ(j["frames"].get<int>(), 11);  // the first frame has no particles
  EXPECT_EQ(j["frames_without_particles"], nlohmann::json::array({1}));
  EXPECT_EQ(j["per_frame"].size(), 11u);
  const double p = j["precision"].get<double>();
  EXPECT_GT(p, 0.0);
  EXPECT_LE(p, 1.0);

  // A missing mask: that frame is named and skipped, the rest scored.
  fs::remove(seq / "masks" / "frame_000005.png");
  r = capture(cli() + " -q eval --masks " + seq.string() + " --particles " + (out / "p.csv").string());
  ASSERT_EQ(r.status, 0) << r.text;
  EXPECT_NE(r.text.find("1 frames with particles have no mask, skipped: 5"), std::string::npos) << r.text;
  EXPECT_NE(r.text.find("10 frames scored"), std::string::npos) << r.text;

  // Masks of another size: one line naming the file and both sizes.
  const fs::path small = scene("small", "80x60");
  r = capture(cli() + " -q eval --masks " + small.string() + " --particles " + (out / "p.csv").string());
  EXPECT_EQ(r.status, 1) << r.text;
  EXPECT_NE(r.text.find("frame_000002.png: mask is 80x60, the particles' frames are 160x120"), std::string::npos)
      << r.text;
}

TEST(CliParticles, BadArguments) {
  auto r = capture(cli() + " eval --masks /tmp");
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.text.find("--masks needs --particles FILE"), std::string::npos) << r.text;
  r = capture(cli() + " eval --particles p.csv");
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.text.find("--particles needs --masks DIR"), std::string::npos) << r.text;
  const fs::path seq = egotrack::test::sample_dir();
  const fs::path out = egotrack::test::scratch("cli_particles/clash");
  r = capture(cli() + " -q track " + seq.string() + " --tracks " + (out / "x.txt").string() + " --particles-out " +
              (out / "x.txt").string());
  EXPECT_EQ(r.status, 2) << r.text;
  EXPECT_NE(r.text.find("tracks (--tracks) and particles (--particles-out) are both"), std::string::npos) << r.text;
  r = capture(cli() + " -q eval --masks " + out.string() + " --particles " + (out / "none.csv").string());
  EXPECT_EQ(r.status, 1) << r.text;
  EXPECT_NE(r.text.find("no object masks"), std::string::npos) << r.text;
}

}  // namespace
