// Particle precision on hand-made masks and particles (the sums are in the comments), the
// mask folders of each naming, and the particles file.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "egotrack/core/error.hpp"
#include "egotrack/evaluation/particle_precision.hpp"
#include "egotrack/io/object_masks.hpp"
#include "egotrack/io/particles_csv.hpp"
#include "test_support.hpp"

namespace egotrack {
namespace {
namespace fs = std::filesystem;

Particle at(float x, float y, float w) { return Particle{x, y, 0, 0, w}; }

// A 10x8 mask with the object on columns 4-6, rows 2-4.
cv::Mat box_mask() {
  cv::Mat m(8, 10, CV_8U, cv::Scalar(0));
  m(cv::Rect(4, 2, 3, 3)).setTo(255);
  return m;
}

TEST(ParticlePrecision, WeightOnMaskCountsNearestPixelCentres) {
  const std::vector<Particle> p{
      at(5, 3, 0.25f),     // inside
      at(3.6f, 2, 0.125f), // rounds to column 4: inside
      at(3.4f, 2, 0.5f),   // rounds to column 3: outside
      at(6.4f, 4.4f, 0.0625f),  // rounds to (6, 4): inside
      at(-3, 3, 0.03125f),      // outside the frame: in the total only
      at(5, 30, 0.03125f)};
  const auto w = weight_on_mask(p, box_mask());
  EXPECT_DOUBLE_EQ(w.total, 1.0);
  EXPECT_DOUBLE_EQ(w.on_objects, 0.25 + 0.125 + 0.0625);
  EXPECT_DOUBLE_EQ(w.precision(), 0.4375);
  EXPECT_DOUBLE_EQ(weight_on_mask({}, box_mask()).precision(), 0.0);
  EXPECT_THROW((void)weight_on_mask(p, cv::Mat(8, 10, CV_8UC3)), std::invalid_argument);
}

fs::path write_mask(const fs::path& dir, const std::string& name, const cv::Mat& m) {
  fs::create_directories(dir);
  const fs::path p = dir / name;
  EXPECT_TRUE(cv::imwrite(p.string(), m));
  return p;
}

TEST(ParticlePrecision, SequenceScoresFramesWithMaskAndNamesTheOthers) {
  const fs::path dir = test::scratch("particle_precision/davis") / "Annotations";
  // DAVIS names are 0-based: 00000.png is frame 1. Frame 3's mask (00002.png) is missing.
  for (const char* name : {"00000.png", "00001.png", "00003.png"}) write_mask(dir, name, box_mask());
  const auto masks = list_object_masks(dir.parent_path());  // the folder holding Annotations/
  ASSERT_EQ(masks.size(), 3u);
  EXPECT_EQ(masks[0].frame, 1);
  EXPECT_EQ(masks[2].frame, 4);

  ParticleLog log;
  log.size = {10, 8};
  log.frames = {{2, {at(5, 3, 0.5f), at(0, 0, 0.5f)}},  // 0.5 of 1 on the object
                {3, {at(5, 3, 1.0f)}},                  // no mask: skipped
                {4, {at(5, 3, 1.0f), at(0, 0, 3.0f)}},  // 1 of 4
                {5, {at(5, 3, 1.0f)}}};                 // no mask: skipped
  const auto r = particle_precision(log, masks);
  ASSERT_EQ(r.per_frame.size(), 2u);
  EXPECT_EQ(r.per_frame[0].frame, 2);
  EXPECT_DOUBLE_EQ(r.per_frame[0].precision, 0.5);
  EXPECT_EQ(r.per_frame[1].frame, 4);
  EXPECT_DOUBLE_EQ(r.per_frame[1].precision, 0.25);
  EXPECT_EQ(r.per_frame[1].particles, 2);
  // Overall: weighted by each frame's total weight, (0.5 + 1) / (1 + 4), not (0.5 + 0.25) / 2.
  EXPECT_DOUBLE_EQ(r.precision, 0.3);
  EXPECT_EQ(r.without_mask, (std::vector<int>{3, 5}));
  EXPECT_EQ(r.without_particles, (std::vector<int>{1}));
  EXPECT_EQ(frame_ranges({1, 2, 3, 5, 7, 8}), "1-3, 5, 7-8");
}

TEST(ParticlePrecision, MaskOfAnotherSizeNamesTheFileAndBothSizes) {
  const fs::path dir = test::scratch("particle_precision/size");
  write_mask(dir, "00000.png", box_mask());
  ParticleLog log;
  log.size = {20, 16};
  log.frames = {{1, {at(5, 3, 1.0f)}}};
  try {
    (void)particle_precision(log, list_object_masks(dir));
    FAIL() << "no error";
  } catch (const InputError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("00000.png"), std::string::npos) << m;
    EXPECT_NE(m.find("10x8"), std::string::npos) << m;
    EXPECT_NE(m.find("20x16"), std::string::npos) << m;
  }
}

TEST(ObjectMasks, FbmsAndSynthNamingAndConventions) {
  const fs::path root = test::scratch("particle_precision/fbms");
  // FBMS: 255 is background, any other grey an object; the number is the frame's.
  cv::Mat fbms(8, 10, CV_8U, cv::Scalar(255));
  fbms(cv::Rect(0, 0, 2, 2)).setTo(0);
  fbms(cv::Rect(8, 6, 2, 2)).setTo(128);
  write_mask(root / "GroundTruth", "bear02_0020_gt.pgm", fbms);
  write_mask(root / "GroundTruth", "notes.png", fbms);  // no number: not a mask
  const auto masks = list_object_masks(root);
  ASSERT_EQ(masks.size(), 1u);
  EXPECT_EQ(masks[0].frame, 20);
  EXPECT_EQ(masks[0].convention, MaskConvention::BelowWhite);
  const cv::Mat m = read_object_mask(masks[0]);
  EXPECT_EQ(cv::countNonZero(m), 8);
  EXPECT_EQ(m.at<std::uint8_t>(0, 0), 255);
  EXPECT_EQ(m.at<std::uint8_t>(7, 9), 255);
  EXPECT_EQ(m.at<std::uint8_t>(4, 4), 0);

  // Synth: frame_000003.png is frame 3; a colour mask marks every non-black pixel.
  const fs::path synth = test::scratch("particle_precision/synth");
  cv::Mat colour(8, 10, CV_8UC3, cv::Scalar(0, 0, 0));
  colour(cv::Rect(4, 2, 3, 3)).setTo(cv::Scalar(1, 0, 0));  // darker than any grey rounding keeps
  write_mask(synth / "masks", "frame_000003.png", colour);
  const auto s = list_object_masks(synth);
  ASSERT_EQ(s.size(), 1u);
  EXPECT_EQ(s[0].frame, 3);
  EXPECT_EQ(cv::countNonZero(read_object_mask(s[0])), 9);

  // Two files for one frame: refused, naming both.
  write_mask(synth / "masks", "00002.png", colour);
  try {
    (void)list_object_masks(synth);
    FAIL() << "no error";
  } catch (const InputError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("00002.png"), std::string::npos) << msg;
    EXPECT_NE(msg.find("frame_000003.png"), std::string::npos) << msg;
  }
  EXPECT_THROW((void)list_object_masks(root / "nothing-here"), InputError);
  EXPECT_THROW((void)list_object_masks(test::scratch("particle_precision/empty")), InputError);
}

// FBMS draws some objects as an outline with gaps (bear02): the object is what it encloses.
TEST(ObjectMasks, FbmsOutlineWithGapsIsFilled) {
  const fs::path root = test::scratch("particle_precision/outline");
  cv::Mat m(100, 100, CV_8U, cv::Scalar(255));
  cv::circle(m, {50, 50}, 25, cv::Scalar(127), 1);
  for (int x : {20, 45, 70}) m(cv::Rect(x, 0, 4, 100)).setTo(255);  // three 4-px gaps in the outline
  write_mask(root, "seq_0005_gt.pgm", m);
  const auto masks = list_object_masks(root);
  ASSERT_EQ(masks.size(), 1u);
  const int area = cv::countNonZero(read_object_mask(masks[0]));
  const double disc = CV_PI * 25 * 25;  // 1963
  EXPECT_NEAR(area, disc, 0.1 * disc);
  // A dense region stays as it is (no interior to add).
  cv::Mat region(100, 100, CV_8U, cv::Scalar(255));
  region(cv::Rect(10, 10, 30, 20)).setTo(0);
  write_mask(root, "seq_0006_gt.pgm", region);
  EXPECT_EQ(cv::countNonZero(read_object_mask(list_object_masks(root)[1])), 600);
}

TEST(ParticlesCsv, RoundTripInInputPixelsAndBadFiles) {
  const fs::path dir = test::scratch("particle_precision/csv");
  const fs::path file = dir / "particles.csv";
  {
    ParticleCsvWriter w(file, {20, 16});
    const std::vector<Particle> a{at(1.5f, 2.25f, 0.75f), at(3, 4, 0.25f)};
    w.write(2, a, {2.0, 2.0});  // processed at half size: written doubled
    w.write(3, std::vector<Particle>{});
    w.write(4, std::vector<Particle>{at(5, 6, 1.0f)});
    EXPECT_FALSE(fs::exists(file));  // only complete files appear under the real name
    w.close();
  }
  const auto log = read_particles_csv(file);
  EXPECT_EQ(log.size, cv::Size(20, 16));
  ASSERT_EQ(log.frames.size(), 2u);  // a frame without particles has no rows
  EXPECT_EQ(log.frames[0].frame, 2);
  ASSERT_EQ(log.frames[0].particles.size(), 2u);
  EXPECT_FLOAT_EQ(log.frames[0].particles[0].x, 3.0f);
  EXPECT_FLOAT_EQ(log.frames[0].particles[0].y, 4.5f);
  EXPECT_FLOAT_EQ(log.frames[0].particles[0].weight, 0.75f);
  EXPECT_EQ(log.frames[1].frame, 4);

  auto expect_error = [&](const std::string& text, const std::string& what) {
    const fs::path bad = dir / "bad.csv";
    std::ofstream(bad) << text;
    try {
      (void)read_particles_csv(bad);
      FAIL() << "no error for " << text;
    } catch (const InputError& e) {
      const std::string m = e.what();
      EXPECT_NE(m.find(bad.string()), std::string::npos) << m;
      EXPECT_NE(m.find(what), std::string::npos) << m;
    }
  };
  expect_error("frame,x,y,weight\n1,2,3,4\n", ":1: expected '# egotrack particles");
  expect_error("# egotrack particles, frame size 20x16\nframe,x,y\n", ":2: expected the header");
  expect_error("# egotrack particles, frame size 20x16\nframe,x,y,weight\n3,1,1,1\n2,1,1,1\n", ":4: frame 2 after frame 3");
  expect_error("# egotrack particles, frame size 20x16\nframe,x,y,weight\n3,1,1,-1\n", ":3: weight -1 is negative");
  expect_error("# egotrack particles, frame size 20x16\n", "no 'frame,x,y,weight' header");
}

}  // namespace
}  // namespace egotrack
