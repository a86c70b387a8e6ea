// FrameSequence: natural sort, extensions, stride/first/last numbering, and every bad input.
#include <gtest/gtest.h>
#if defined(__SANITIZE_ADDRESS__)
#include <sanitizer/lsan_interface.h>
#endif

#include <fstream>
#include <string>
#include <vector>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include "egotrack/core/error.hpp"
#include "egotrack/io/frame_sequence.hpp"
#include "test_support.hpp"

using namespace egotrack;
namespace fs = std::filesystem;

namespace {

// A small image whose content encodes `value`, so the order can be checked from pixels.
cv::Mat image(int value, cv::Size size = {32, 24}) {
  cv::Mat m(size, CV_8UC3, cv::Scalar(value, 255 - value, (value * 7) % 256));
  cv::circle(m, {size.width / 2, size.height / 2}, 4, cv::Scalar(0, 0, 0), cv::FILLED);
  return m;
}

void write_image(const fs::path& p, int value, cv::Size size = {32, 24}) {
  cv::Mat m = image(value, size);
  if (p.extension() == ".pgm") cv::cvtColor(m, m, cv::COLOR_BGR2GRAY);  // PGM is grey only
  ASSERT_TRUE(cv::imwrite(p.string(), m)) << p;
}

// prefix + number + ext, built by appending (g++ 12 warns falsely on chained operator+).
std::string numbered(const std::string& prefix, int i, const std::string& ext) {
  std::string s = prefix;
  s.append(std::to_string(i)).append(ext);
  return s;
}

void write_bytes(const fs::path& p, const std::string& bytes) {
  std::ofstream(p, std::ios::binary) << bytes;
}

template <class F>
std::string error_of(F&& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  } catch (const ConfigError& e) {
    return std::string("config: ") + e.what();
  }
  return "";
}

std::vector<int> indices(FrameSequence& seq) {
  std::vector<int> out;
  while (auto f = seq.next()) out.push_back(f->index);
  return out;
}

}  // namespace

TEST(Frames, NaturalLess) {
  EXPECT_TRUE(FrameSequence::natural_less("img_2.png", "img_10.png"));
  EXPECT_FALSE(FrameSequence::natural_less("img_10.png", "img_2.png"));
  EXPECT_TRUE(FrameSequence::natural_less("frame_000009.png", "frame_000010.png"));
  EXPECT_TRUE(FrameSequence::natural_less("a1b2", "a1b10"));
  EXPECT_TRUE(FrameSequence::natural_less("2.jpg", "10.jpg"));
  EXPECT_TRUE(FrameSequence::natural_less("a.png", "b.png"));
  EXPECT_TRUE(FrameSequence::natural_less("99999999999999999999.png", "100000000000000000000.png"));
  EXPECT_FALSE(FrameSequence::natural_less("x", "x"));
}

TEST(Frames, FolderIsNaturallySorted) {
  const auto dir = test::scratch("frames_natural");
  for (int i : {10, 2, 1, 33, 3}) write_image(dir / numbered("img_", i, ".png"), i);
  const auto files = FrameSequence::list_images(dir);
  std::vector<std::string> names;
  for (const auto& f : files) names.push_back(f.filename().string());
  EXPECT_EQ(names, (std::vector<std::string>{"img_1.png", "img_2.png", "img_3.png", "img_10.png", "img_33.png"}));
  FrameSequence seq(dir);
  EXPECT_FALSE(seq.is_video());
  EXPECT_EQ(seq.size(), 5);
  std::vector<int> values;
  while (auto f = seq.next()) {
    EXPECT_EQ(f->color.type(), CV_8UC3);
    EXPECT_EQ(f->gray.type(), CV_8UC1);
    EXPECT_EQ(f->gray.size(), f->color.size());
    cv::Mat g;
    cv::cvtColor(f->color, g, cv::COLOR_BGR2GRAY);
    EXPECT_EQ(cv::norm(g, f->gray, cv::NORM_INF), 0);
    values.push_back(f->color.at<cv::Vec3b>(0, 0)[0]);
    EXPECT_NEAR(f->timestamp, f->index / seq.fps(), 1e-12);
  }
  EXPECT_EQ(values, (std::vector<int>{1, 2, 3, 10, 33}));
}

TEST(Frames, ExtensionsAndHiddenFiles) {
  const auto dir = test::scratch("frames_ext");
  const std::vector<std::string> good{"a1.PNG", "a2.JpG", "a3.jpeg", "a4.ppm", "a5.pgm", "a6.bmp", "a7.tif", "a8.TIFF"};
  for (std::size_t i = 0; i < good.size(); ++i) write_image(dir / good[i], static_cast<int>(i));
  write_image(dir / ".hidden9.png", 9);
  write_bytes(dir / "notes.txt", "not an image");
  write_bytes(dir / "a10.gif", "GIF89a");
  fs::create_directories(dir / "sub.png");  // a folder named like an image
  write_image(dir / "sub.png" / "x.png", 1);
  const auto files = FrameSequence::list_images(dir);
  std::vector<std::string> names;
  for (const auto& f : files) names.push_back(f.filename().string());
  EXPECT_EQ(names, good);
  FrameSequence seq(dir);
  EXPECT_EQ(indices(seq), (std::vector<int>{1, 2, 3, 4, 5, 6, 7, 8}));
}

TEST(Frames, StrideFirstLastNumbering) {
  const auto dir = test::scratch("frames_stride");
  for (int i = 1; i <= 10; ++i) write_image(dir / numbered("f", i, ".png"), i);
  {
    FrameSequence seq(dir, {.stride = 3, .first = 2, .last = 9});
    EXPECT_EQ(seq.size(), 3);
    std::vector<int> values;
    std::vector<int> idx;
    while (auto f = seq.next()) {
      idx.push_back(f->index);
      values.push_back(f->color.at<cv::Vec3b>(0, 0)[0]);
    }
    EXPECT_EQ(idx, (std::vector<int>{2, 5, 8}));
    EXPECT_EQ(values, idx);  // the index is the position in the input, before the stride
  }
  {
    FrameSequence seq(dir, {.stride = 4});
    EXPECT_EQ(seq.size(), 3);
    EXPECT_EQ(indices(seq), (std::vector<int>{1, 5, 9}));
  }
  {
    FrameSequence seq(dir, {.first = 7, .last = 100});
    EXPECT_EQ(indices(seq), (std::vector<int>{7, 8, 9, 10}));
  }
  {
    FrameSequence seq(dir, {.resize = {16, 12}});
    auto f = seq.next();
    ASSERT_TRUE(f);
    EXPECT_EQ(f->color.size(), cv::Size(16, 12));
    EXPECT_EQ(f->gray.size(), cv::Size(16, 12));
  }
  EXPECT_NE(error_of([&] { FrameSequence s(dir, {.first = 11}); }).find("frames.first"), std::string::npos);
  EXPECT_NE(error_of([&] { FrameSequence s(dir, {.stride = 0}); }).find("frames.stride"), std::string::npos);
  EXPECT_NE(error_of([&] { FrameSequence s(dir, {.first = 5, .last = 3}); }).find("frames.last"), std::string::npos);
}

TEST(Frames, MissingFolder) {
  const auto missing = test::scratch("frames_missing") / "nope";
  const std::string e = error_of([&] { FrameSequence s(missing); });
  EXPECT_NE(e.find(missing.string()), std::string::npos) << e;
  EXPECT_NE(e.find("no such"), std::string::npos) << e;
}

TEST(Frames, EmptyFolder) {
  const auto dir = test::scratch("frames_empty");
  write_bytes(dir / "readme.txt", "no images here");
  const std::string e = error_of([&] { FrameSequence s(dir); });
  EXPECT_NE(e.find(dir.string()), std::string::npos) << e;
  EXPECT_NE(e.find("no images"), std::string::npos) << e;
  EXPECT_FALSE(FrameSequence::is_dataset_root(dir));
}

TEST(Frames, DatasetRootIsRecognised) {
  const auto dir = test::scratch("frames_root");
  fs::create_directories(dir / "sequences" / "seq1");
  write_image(dir / "sequences" / "seq1" / "0001.png", 1);
  EXPECT_TRUE(FrameSequence::is_dataset_root(dir));
  EXPECT_FALSE(FrameSequence::is_dataset_root(dir / "sequences" / "seq1"));
  const std::string e = error_of([&] { FrameSequence s(dir); });
  EXPECT_NE(e.find("dataset root"), std::string::npos) << e;
}

TEST(Frames, OneImageOnlyYieldsOneFrame) {
  const auto dir = test::scratch("frames_one");
  write_image(dir / "only.png", 5);
  FrameSequence seq(dir);
  EXPECT_EQ(seq.size(), 1);
  EXPECT_EQ(indices(seq), std::vector<int>{1});
  EXPECT_FALSE(seq.next());
  // A single image file is a one-frame sequence too.
  FrameSequence file(dir / "only.png");
  EXPECT_EQ(indices(file), std::vector<int>{1});
}

TEST(Frames, CorruptImageIsSkippedWithAWarningOrFatalWhenStrict) {
  const auto dir = test::scratch("frames_corrupt");
  write_image(dir / "f1.png", 1);
  write_bytes(dir / "f2.png", "\x89PNG\r\n\x1a\n this is not really a png");
  write_image(dir / "f3.png", 3);
  std::vector<std::string> warnings;
  FrameSequence seq(dir);
  seq.set_warning_handler([&](const std::string& w) { warnings.push_back(w); });
  EXPECT_EQ(indices(seq), (std::vector<int>{1, 3}));
  ASSERT_EQ(warnings.size(), 1u);
  EXPECT_NE(warnings[0].find((dir / "f2.png").string()), std::string::npos) << warnings[0];

  FrameSequence strict(dir, {.strict = true});
  ASSERT_TRUE(strict.next());
  const std::string e = error_of([&] { (void)strict.next(); });
  EXPECT_NE(e.find((dir / "f2.png").string()), std::string::npos) << e;
}

TEST(Frames, ChangingSizeNamesTheFileAndBothSizes) {
  const auto dir = test::scratch("frames_size");
  write_image(dir / "f1.png", 1, {32, 24});
  write_image(dir / "f2.png", 2, {32, 24});
  write_image(dir / "f3.png", 3, {40, 30});
  FrameSequence seq(dir);
  ASSERT_TRUE(seq.next());
  ASSERT_TRUE(seq.next());
  const std::string e = error_of([&] { (void)seq.next(); });
  EXPECT_NE(e.find((dir / "f3.png").string()), std::string::npos) << e;
  EXPECT_NE(e.find("40x30"), std::string::npos) << e;
  EXPECT_NE(e.find("32x24"), std::string::npos) << e;
  // Also with resize: the input must not change size.
  FrameSequence resized(dir, {.resize = {16, 12}});
  ASSERT_TRUE(resized.next());
  ASSERT_TRUE(resized.next());
  EXPECT_THROW((void)resized.next(), InputError);
}

// The working size (TrackerConfig::working_width): wide input is scaled to max_width with
// its aspect, points carried back by to_input_scale(); --resize wins; narrow input is kept.
TEST(Frames, MaxWidthScalesWideInputDownOnly) {
  const auto dir = test::scratch("frames_max_width");
  for (int i = 1; i <= 2; ++i) write_image(dir / numbered("f", i, ".png"), 10 * i, {200, 100});
  FrameSequence wide(dir, {.max_width = 80});
  const auto f = wide.next();
  ASSERT_TRUE(f);
  EXPECT_EQ(f->color.size(), cv::Size(80, 40));
  EXPECT_EQ(f->gray.size(), cv::Size(80, 40));
  EXPECT_EQ(wide.input_size(), cv::Size(200, 100));
  EXPECT_EQ(wide.to_input_scale(), cv::Point2d(2.5, 2.5));
  ASSERT_TRUE(wide.next());
  FrameSequence narrow(dir, {.max_width = 400});
  EXPECT_EQ(narrow.next()->color.size(), cv::Size(200, 100));
  EXPECT_EQ(narrow.to_input_scale(), cv::Point2d(1, 1));
  FrameSequence both(dir, {.resize = {50, 50}, .max_width = 80});
  EXPECT_EQ(both.next()->color.size(), cv::Size(50, 50));
  const std::string e = error_of([&] { FrameSequence s(dir, {.max_width = 3}); });
  EXPECT_NE(e.find("frames.max_width"), std::string::npos) << e;
}

TEST(Frames, VideoThatCannotBeOpened) {
#if defined(__SANITIZE_ADDRESS__)
  // OpenCV probes its capture backends here; the USB probe leaks libusb's context from a
  // module it unloads again, so LeakSanitizer cannot match a suppression by name.
  __lsan::ScopedDisabler not_our_leak;
#endif
  const auto dir = test::scratch("frames_badvideo");
  write_bytes(dir / "broken.avi", "RIFF....AVI definitely not a video");
  const std::string e = error_of([&] { FrameSequence s(dir / "broken.avi"); });
  EXPECT_NE(e.find((dir / "broken.avi").string()), std::string::npos) << e;
  EXPECT_NE(e.find("cannot open video"), std::string::npos) << e;
  const std::string m = error_of([&] { FrameSequence s(dir / "missing.mp4"); });
  EXPECT_NE(m.find("no such"), std::string::npos) << m;
}

TEST(Frames, MjpgVideoReadsBackWithTheRightCount) {
  const auto dir = test::scratch("frames_video");
  const auto file = dir / "clip.avi";
  {
    cv::VideoWriter writer(file.string(), cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), 25.0, cv::Size(64, 48));
    ASSERT_TRUE(writer.isOpened());
    for (int i = 0; i < 12; ++i) writer.write(image(20 * i, {64, 48}));
  }
  FrameSequence seq(file);
  EXPECT_TRUE(seq.is_video());
  EXPECT_EQ(seq.size(), 12);
  EXPECT_NEAR(seq.fps(), 25.0, 1e-6);
  std::vector<int> idx;
  while (auto f = seq.next()) {
    idx.push_back(f->index);
    EXPECT_EQ(f->color.size(), cv::Size(64, 48));
    EXPECT_EQ(f->gray.type(), CV_8UC1);
    // The content survives (JPEG): the blue channel encodes the frame number.
    EXPECT_NEAR(f->color.at<cv::Vec3b>(2, 2)[0], 20 * (f->index - 1), 6);
    EXPECT_EQ(f->source, file.string());
  }
  EXPECT_EQ(idx.size(), 12u);
  EXPECT_EQ(idx.front(), 1);
  EXPECT_EQ(idx.back(), 12);

  // A given frame rate (--fps) wins over the video's metadata, time stamps follow it.
  FrameSequence retimed(file, {.fps = 10.0});
  EXPECT_DOUBLE_EQ(retimed.fps(), 10.0);
  const auto first = retimed.next();
  ASSERT_TRUE(first);
  EXPECT_NEAR(first->timestamp, first->index / 10.0, 1e-12);

  FrameSequence strided(file, {.stride = 5, .first = 2});
  EXPECT_EQ(strided.size(), 3);
  std::vector<int> values;
  idx.clear();
  while (auto f = strided.next()) {
    idx.push_back(f->index);
    values.push_back(f->color.at<cv::Vec3b>(2, 2)[0]);
  }
  EXPECT_EQ(idx, (std::vector<int>{2, 7, 12}));
  ASSERT_EQ(values.size(), 3u);
  for (std::size_t i = 0; i < 3; ++i) EXPECT_NEAR(values[i], 20 * (idx[i] - 1), 6);

  // Reading into one Frame reuses its buffers (no fresh memory per frame) and gives the same
  // pixels as next().
  FrameSequence fresh(file), reuse(file);
  Frame into;
  const uchar* data = nullptr;
  int n = 0;
  while (reuse.next(into)) {
    auto f = fresh.next();
    ASSERT_TRUE(f);
    EXPECT_EQ(into.index, f->index);
    EXPECT_EQ(cv::norm(into.color, f->color, cv::NORM_INF), 0);
    EXPECT_EQ(cv::norm(into.gray, f->gray, cv::NORM_INF), 0);
    if (n++ > 0) {
      EXPECT_EQ(into.color.data, data) << "buffer reallocated at frame " << into.index;
    }
    data = into.color.data;
  }
  EXPECT_EQ(n, 12);
  EXPECT_FALSE(fresh.next());

  FrameSequence window(file, {.first = 4, .last = 6});
  EXPECT_EQ(window.size(), 3);
  EXPECT_EQ(indices(window), (std::vector<int>{4, 5, 6}));

  // The working size on a video (decoded into the caller's frame, then scaled).
  FrameSequence small(file, {.max_width = 32});
  Frame g;
  for (int i = 0; i < 2; ++i) {
    ASSERT_TRUE(small.next(g));
    EXPECT_EQ(g.color.size(), cv::Size(32, 24));
    EXPECT_NEAR(g.color.at<cv::Vec3b>(1, 1)[0], 20 * (g.index - 1), 8);
  }
}

// The real sequences of the shared data (research only, never bundled): folder layouts of
// DAVIS (0-based names), FBMS (extra files and a GroundTruth subfolder) and a MOT17 root.
TEST(Frames, SharedRealSequences) {
  const auto data = test::shared_data_dir();
  if (data.empty()) GTEST_SKIP() << "no shared data";
  const auto davis = data / "davis" / "car-shadow" / "JPEGImages";
  if (fs::is_directory(davis)) {
    FrameSequence seq(davis, {.stride = 10});
    EXPECT_EQ(seq.size(), 4);  // 40 frames 00000.jpg ... 00039.jpg
    auto f = seq.next();
    ASSERT_TRUE(f);
    EXPECT_EQ(f->index, 1);
    EXPECT_EQ(fs::path(f->source).filename(), "00000.jpg");
    EXPECT_EQ(f->size(), cv::Size(854, 480));
  }
  const auto bear = data / "fbms-bear02";
  if (fs::is_directory(bear)) {
    FrameSequence seq(bear, {.stride = 15});
    EXPECT_EQ(seq.size(), 31);  // 458 frames: 1, 16, ..., 451
    std::vector<int> idx = indices(seq);
    ASSERT_EQ(idx.size(), 31u);
    EXPECT_EQ(idx[1], 16);
    EXPECT_EQ(idx.back(), 451);
  }
  const auto mot = data / "mot17-mini";
  if (fs::is_directory(mot)) {
    EXPECT_TRUE(FrameSequence::is_dataset_root(mot));
    EXPECT_THROW(FrameSequence{mot}, InputError);
  }
}

namespace {

// Images 1..n in memory with stamps 10 + k/4 s; `broken` is unreadable (the ROS build's bag
// source reports an encoding it cannot read this way).
class MemorySource final : public ImageSource {
 public:
  MemorySource(int n, int broken) : n_(n), broken_(broken) {}
  bool read(SourceImage& out) override {
    if (k_ == n_) return false;
    ++k_;
    out.source = "memory #" + std::to_string(k_);
    out.stamp = 10.0 + k_ / 4.0;
    out.problem = k_ == broken_ ? "image encoding '16UC1' cannot be read" : "";
    if (k_ == broken_) out.color.release();
    else image(k_).copyTo(out.color);
    return true;
  }
  bool skip() override {
    if (k_ == n_) return false;
    ++k_;
    ++skipped;
    return true;
  }
  [[nodiscard]] int count() const override { return n_; }
  [[nodiscard]] double fps() const override { return 4.0; }
  int skipped = 0;

 private:
  int n_, broken_, k_ = 0;
};

}  // namespace

TEST(FrameSequenceImageSource, StrideStampsAndUnreadableImagesAsForAVideo) {
  auto owned = std::make_unique<MemorySource>(9, 5);
  MemorySource* source = owned.get();
  FrameSequenceOptions o;
  o.first = 3;
  o.stride = 2;
  FrameSequence seq(std::move(owned), "memory", o);
  EXPECT_FALSE(seq.is_video());
  EXPECT_DOUBLE_EQ(seq.fps(), 4.0);
  EXPECT_EQ(seq.size(), 4);  // 3, 5, 7, 9
  std::vector<std::string> warnings;
  seq.set_warning_handler([&](const std::string& w) { warnings.push_back(w); });
  std::vector<int> indices;
  std::vector<double> stamps;
  while (auto f = seq.next()) {
    indices.push_back(f->index);
    stamps.push_back(f->timestamp);
    EXPECT_EQ(f->color.type(), CV_8UC3);
    EXPECT_EQ(f->gray.type(), CV_8UC1);
  }
  EXPECT_EQ(indices, (std::vector<int>{3, 7, 9}));  // 5 unreadable: skipped
  EXPECT_EQ(stamps, (std::vector<double>{10.75, 11.75, 12.25}));
  ASSERT_EQ(warnings.size(), 1U);
  EXPECT_NE(warnings[0].find("memory #5: image encoding '16UC1' cannot be read"), std::string::npos) << warnings[0];
  EXPECT_EQ(source->skipped, 5);  // 1, 2, 4, 6 and 8 passed over without decoding
}

TEST(FrameSequenceImageSource, StrictMakesAnUnreadableImageAnError) {
  FrameSequenceOptions o;
  o.strict = true;
  FrameSequence seq(std::make_unique<MemorySource>(3, 2), "memory", o);
  EXPECT_TRUE(seq.next());
  EXPECT_THROW((void)seq.next(), InputError);
}
