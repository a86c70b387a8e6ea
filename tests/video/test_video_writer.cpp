#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <optional>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include "egotrack/core/error.hpp"
#include "egotrack/video/render.hpp"
#include "egotrack/video/video_writer.hpp"
#include "render_fixture.hpp"
#include "test_support.hpp"

using namespace egotrack;
namespace fs = std::filesystem;

namespace {

// A frame whose content says which one it is: a bright bar that moves with the index.
cv::Mat numbered_frame(cv::Size size, int i) {
  cv::Mat m(size, CV_8UC3, cv::Scalar(40, 40, 40));
  const int x = (i * 17) % (size.width - 20);
  cv::rectangle(m, cv::Rect(x, 0, 20, size.height), cv::Scalar(240, 240, 240), cv::FILLED);
  return m;
}

struct VideoInfo {
  int frames = 0;
  cv::Size size;
};

// Decodes the whole file: frame count by reading, not the container's (possibly estimated) claim.
VideoInfo read_video(const fs::path& p) {
  cv::VideoCapture cap(p.string());
  VideoInfo info;
  if (!cap.isOpened()) return info;
  cv::Mat f;
  while (cap.read(f)) {
    if (info.frames == 0) info.size = f.size();
    ++info.frames;
  }
  return info;
}

}  // namespace

TEST(VideoWriter, Mp4IsH264AndRoundTrips) {
  const auto dir = test::scratch("video_mp4");
  const fs::path out = dir / "overlay.mp4";
  const cv::Size size(640, 480);
  {
    VideoSink sink(out, size, 10.0);
    EXPECT_EQ(sink.codec(), "avc1");  // NOTES.md: H.264 in mp4 is available with Debian's OpenCV
    EXPECT_FALSE(sink.fell_back());
    EXPECT_EQ(sink.path(), out);
    for (int i = 0; i < 12; ++i) sink.write(numbered_frame(size, i));
    // While writing only the part file exists, under a name that keeps the .mp4 extension.
    EXPECT_FALSE(fs::exists(out));
    EXPECT_TRUE(fs::exists(sink.part_path()));
    EXPECT_EQ(sink.part_path().extension(), ".mp4");
    sink.close();
    EXPECT_TRUE(fs::exists(out));
    EXPECT_FALSE(fs::exists(sink.part_path()));
    EXPECT_EQ(sink.frames_written(), 12);
  }
  const VideoInfo info = read_video(out);
  EXPECT_EQ(info.frames, 12);
  EXPECT_EQ(info.size, size);
  // Browsers play H.264 Baseline / Main / High (8-bit 4:2:0), not High 4:4:4 (244) or 4:2:2
  // (122): the avcC box after its fourcc holds configurationVersion 1, then the profile.
  std::ifstream file(out, std::ios::binary);
  const std::string bytes((std::istreambuf_iterator<char>(file)), std::istreambuf_iterator<char>());
  const auto avcc = bytes.find("avcC");
  ASSERT_NE(avcc, std::string::npos);
  ASSERT_LT(avcc + 5, bytes.size());
  EXPECT_EQ(static_cast<unsigned char>(bytes[avcc + 4]), 1);
  const int profile = static_cast<unsigned char>(bytes[avcc + 5]);
  EXPECT_TRUE(profile == 66 || profile == 77 || profile == 100) << "H.264 profile_idc " << profile;
  // Content survives encoding: the bar of frame 5 is where it was drawn.
  cv::VideoCapture cap(out.string());
  cv::Mat f;
  for (int i = 0; i <= 5; ++i) ASSERT_TRUE(cap.read(f));
  const int x = (5 * 17) % (size.width - 20) + 10;
  EXPECT_GT(f.at<cv::Vec3b>(240, x)[1], 200);
  EXPECT_LT(f.at<cv::Vec3b>(240, (x + 300) % size.width)[1], 80);
}

TEST(VideoWriter, RenderedVideoWithAndWithoutPanels) {
  const auto dir = test::scratch("video_panels");
  const auto scene = test::make_render_scene({320, 240});
  for (const bool panels : {false, true}) {
    RenderConfig cfg;
    cfg.panels = panels;
    Renderer renderer(cfg);
    const fs::path out = dir / (panels ? "panels.mp4" : "single.mp4");
    const cv::Size size = renderer.output_size(scene.frame.size());
    VideoSink sink(out, size, 15.0);
    for (int i = 0; i < 8; ++i) sink.write(renderer.render(scene.input(i > 0)));
    sink.close();
    const VideoInfo info = read_video(out);
    EXPECT_EQ(info.frames, 8) << out;
    EXPECT_EQ(info.size, size) << out;
    if (panels) {
      EXPECT_EQ(info.size.width, 3 * renderer.layout(scene.frame.size()).panel.width);
    }
  }
  EXPECT_EQ(read_video(dir / "panels.mp4").size.width, 3 * read_video(dir / "single.mp4").size.width);
}

TEST(VideoWriter, UnwindingLeavesAPlayablePartFile) {
  const auto dir = test::scratch("video_dtor");
  const fs::path out = dir / "cut.mp4";
  const cv::Size size(320, 240);
  try {
    VideoSink sink(out, size, 10.0);
    for (int i = 0; i < 5; ++i) sink.write(numbered_frame(size, i));
    throw std::runtime_error("interrupted");
  } catch (const std::runtime_error&) {
  }
  // The final name is kept for complete runs; the part file is a finished, playable video.
  EXPECT_FALSE(fs::exists(out));
  ASSERT_TRUE(fs::exists(dir / "cut.part.mp4"));
  EXPECT_EQ(read_video(dir / "cut.part.mp4").frames, 5);
}

TEST(VideoWriter, AviAsksForMjpg) {
  const auto dir = test::scratch("video_avi");
  const fs::path out = dir / "overlay.avi";
  const cv::Size size(320, 240);
  VideoSink sink(out, size, 10.0);
  EXPECT_EQ(sink.codec(), "MJPG");
  EXPECT_FALSE(sink.fell_back());
  EXPECT_EQ(sink.part_path(), dir / "overlay.part.avi");
  for (int i = 0; i < 4; ++i) sink.write(numbered_frame(size, i));
  EXPECT_FALSE(fs::exists(out));
  sink.close();
  EXPECT_FALSE(fs::exists(sink.part_path()));
  const VideoInfo info = read_video(out);
  EXPECT_EQ(info.frames, 4);
  EXPECT_EQ(info.size, size);
}

TEST(VideoWriter, FallsBackToMjpgAviWhenH264CannotOpen) {
  const auto dir = test::scratch("video_fallback");
  // No FFmpeg muxer is named ".nomux", so the H.264 writer cannot open.
  const fs::path out = dir / "overlay.nomux";
  const cv::Size size(320, 240);
  VideoSink sink(out, size, 10.0);
  EXPECT_TRUE(sink.fell_back());
  EXPECT_EQ(sink.codec(), "MJPG");
  EXPECT_EQ(sink.path(), dir / "overlay.avi");
  for (int i = 0; i < 3; ++i) sink.write(numbered_frame(size, i));
  sink.close();
  EXPECT_EQ(read_video(sink.path()).frames, 3);
  EXPECT_FALSE(fs::exists(out));
}

TEST(VideoWriter, ReplacesAnOlderFileOnlyWhenDone) {
  const auto dir = test::scratch("video_replace");
  const fs::path out = dir / "overlay.mp4";
  const cv::Size size(320, 240);
  {
    VideoSink first(out, size, 10.0);
    for (int i = 0; i < 3; ++i) first.write(numbered_frame(size, i));
    first.close();
  }
  VideoSink second(out, size, 10.0);
  for (int i = 0; i < 6; ++i) second.write(numbered_frame(size, i));
  EXPECT_EQ(read_video(out).frames, 3);  // the old, complete file until close
  second.close();
  EXPECT_EQ(read_video(out).frames, 6);
}

TEST(VideoWriter, NoFramesLeavesNothing) {
  const auto dir = test::scratch("video_empty");
  const fs::path out = dir / "overlay.mp4";
  { VideoSink sink(out, {320, 240}, 10.0); }
  EXPECT_TRUE(fs::is_empty(dir));
  {
    VideoSink sink(out, {320, 240}, 10.0);
    sink.close();
  }
  EXPECT_TRUE(fs::is_empty(dir));
}

TEST(VideoWriter, ErrorsNameThePath) {
  const auto dir = test::scratch("video_errors");
  std::ofstream(dir / "a_file") << "x";
  const fs::path bad = dir / "a_file" / "overlay.mp4";  // parent is a regular file
  try {
    VideoSink sink(bad, {320, 240}, 10.0);
    ADD_FAILURE() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find((dir / "a_file").string()), std::string::npos) << e.what();
  }
  VideoSink sink(dir / "ok.mp4", {320, 240}, 10.0);
  EXPECT_THROW(sink.write(cv::Mat(100, 100, CV_8UC3)), std::invalid_argument);
  EXPECT_THROW(sink.write(cv::Mat(240, 320, CV_8UC1)), std::invalid_argument);
  sink.write(numbered_frame({320, 240}, 0));
  sink.close();
  EXPECT_THROW(sink.write(numbered_frame({320, 240}, 1)), std::logic_error);
  EXPECT_THROW(VideoSink(dir / "x.mp4", {0, 0}, 10.0), std::invalid_argument);
  EXPECT_THROW(VideoSink(dir / "x.mp4", {320, 240}, 0.0), std::invalid_argument);
}

TEST(PngSink, NumberedLosslessFrames) {
  const auto dir = test::scratch("png_sink") / "frames";
  PngSink sink(dir);
  std::vector<cv::Mat> written;
  for (int i = 0; i < 3; ++i) {
    written.push_back(numbered_frame({320, 240}, i));
    EXPECT_EQ(sink.next_path(), dir / ("frame_00000" + std::to_string(i + 1) + ".png"));
    sink.write(written.back());
  }
  EXPECT_EQ(sink.frames_written(), 3);
  int files = 0;
  for (const auto& e : fs::directory_iterator(dir)) {
    ++files;
    EXPECT_EQ(e.path().string().find(".part"), std::string::npos) << e.path();
  }
  EXPECT_EQ(files, 3);
  for (int i = 0; i < 3; ++i) {
    const cv::Mat back = cv::imread((dir / ("frame_00000" + std::to_string(i + 1) + ".png")).string());
    ASSERT_FALSE(back.empty());
    EXPECT_EQ(cv::norm(back, written[static_cast<std::size_t>(i)], cv::NORM_INF), 0.0);
  }
}

TEST(PngSink, ErrorsNameTheFolder) {
  const auto dir = test::scratch("png_errors");
  std::ofstream(dir / "a_file") << "x";
  try {
    PngSink sink(dir / "a_file" / "frames");
    ADD_FAILURE() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("a_file"), std::string::npos) << e.what();
  }
}
