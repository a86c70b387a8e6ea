// The live path (io/frame_source.hpp): a video file played at its frame rate stands in for a
// camera. Nothing dropped -> the same frames, hence the same tracks, as reading the file; a
// consumer slower than the frame rate -> frames dropped (newest kept), never queued. Inputs
// that cannot be opened, and a URL that never answers, fail with one clear line in bounded
// time.
#include <gtest/gtest.h>

#include <chrono>
#include <string>
#include <thread>

#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <opencv2/videoio.hpp>

#include "egotrack/core/error.hpp"
#include "egotrack/io/frame_sequence.hpp"
#include "egotrack/io/frame_source.hpp"
#include "egotrack/synthetic/planar_scene.hpp"
#include "egotrack/tracker.hpp"
#include "test_support.hpp"

using namespace egotrack;
namespace fs = std::filesystem;

namespace {

/// A generated sequence with moving objects as an MJPG video at `fps`.
fs::path make_video(const std::string& name, int frames, double fps) {
  const auto dir = test::scratch("live/" + name);
  SynthConfig c;
  c.frames = frames;
  c.size = {160, 120};
  c.seed = 4;
  c.objects = 2;
  c.camera = CameraMotion::Pan;
  const SynthSequence seq = generate_synthetic(c);
  const fs::path file = dir / "clip.avi";
  cv::VideoWriter writer(file.string(), cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), fps, c.size);
  EXPECT_TRUE(writer.isOpened());
  for (const auto& f : seq.frames) writer.write(f.color);
  return file;
}

/// "frame,id,left,top,width,height" of every confirmed track, and the frame indices seen.
struct TrackRun {
  std::string rows;
  std::vector<int> indices;
};

TrackRun track_all(FrameSource& source) {
  Tracker tracker{TrackerConfig{}};
  Frame buffers[2];
  TrackRun run;
  for (int k = 0; source.next(buffers[k]); k ^= 1) {
    const TrackerResult& r = tracker.process(buffers[k]);
    run.indices.push_back(buffers[k].index);
    for (const Track& t : r.confirmed()) {
      run.rows += std::to_string(r.frame) + "," + std::to_string(t.id) + "," + std::to_string(t.box.x) + "," +
                  std::to_string(t.box.y) + "," + std::to_string(t.box.width) + "," + std::to_string(t.box.height) +
                  "\n";
    }
  }
  return run;
}

std::string input_error(const std::string& spec, double timeout) {
  try {
    LiveOptions o;
    o.timeout_seconds = timeout;
    LiveSource source(spec, o);
  } catch (const InputError& e) {
    return e.what();
  }
  ADD_FAILURE() << spec << ": opened";
  return {};
}

}  // namespace

TEST(LiveSource, KindsOfInput) {
  EXPECT_EQ(live_input_kind("0"), "camera");
  EXPECT_EQ(live_input_kind("12"), "camera");
  EXPECT_EQ(live_input_kind("/dev/video2"), "device");
  EXPECT_EQ(live_input_kind("rtsp://cam.local/stream"), "url");
  EXPECT_EQ(live_input_kind("http://10.0.0.2:8080/video"), "url");
  EXPECT_EQ(live_input_kind("v4l2src ! videoconvert ! appsink"), "gstreamer");
  EXPECT_EQ(live_input_kind("data/sample"), "");
  EXPECT_EQ(live_input_kind("clip.mp4"), "");
  EXPECT_EQ(live_input_kind(""), "");
}

TEST(LiveSource, FilePlayedAtItsRateGivesTheFilesTracks) {
  // 10 frames/s: 100 ms per frame, far more than a 160x120 frame takes, so nothing drops.
  const fs::path video = make_video("same", 16, 10.0);
  FrameSequence file(video);
  const TrackRun expected = track_all(file);
  ASSERT_FALSE(expected.rows.empty()) << "no confirmed track: the comparison would be empty";

  auto live = make_frame_source(video.string(), FrameSequenceOptions{}, /*live=*/true, 5.0);
  ASSERT_TRUE(live->live());
  EXPECT_DOUBLE_EQ(live->fps(), 10.0);
  const auto start = std::chrono::steady_clock::now();
  const TrackRun got = track_all(*live);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  const SourceStats s = live->stats();
  EXPECT_EQ(s.dropped, 0);
  EXPECT_EQ(s.captured, 16);
  EXPECT_EQ(s.delivered, 16);
  EXPECT_EQ(got.indices, expected.indices);
  EXPECT_EQ(got.rows, expected.rows);
  EXPECT_GT(seconds, 1.2) << "16 frames at 10 frames/s are paced over 1.5 s, not read at once";
}

TEST(LiveSource, SlowConsumerDropsFramesInsteadOfQueueing) {
  const fs::path video = make_video("slow", 24, 50.0);  // a frame every 20 ms
  LiveSource live(video.string());
  Frame frame;
  std::vector<int> indices;
  while (live.next(frame)) {
    indices.push_back(frame.index);
    std::this_thread::sleep_for(std::chrono::milliseconds(70));  // 3.5 frame periods per frame
  }
  const SourceStats s = live.stats();
  EXPECT_EQ(s.captured, 24);
  EXPECT_GT(s.dropped, 0);
  EXPECT_EQ(s.delivered + s.dropped, s.captured);
  EXPECT_EQ(static_cast<long long>(indices.size()), s.delivered);
  ASSERT_FALSE(indices.empty());
  for (std::size_t i = 1; i < indices.size(); ++i) EXPECT_GT(indices[i], indices[i - 1]);
  EXPECT_EQ(indices.back(), 24) << "the newest frame is kept, the older ones are dropped";
}

TEST(LiveSource, CameraThatCannotBeOpened) {
  const std::string what = input_error("/dev/video97", 3.0);
  EXPECT_NE(what.find("/dev/video97: cannot open device"), std::string::npos) << what;
  EXPECT_EQ(what.find('\n'), std::string::npos) << what;
}

TEST(LiveSource, MissingFileIsNotALiveInput) {
  const std::string what = input_error("no/such/clip.avi", 3.0);
  EXPECT_NE(what.find("no such video file"), std::string::npos) << what;
}

TEST(LiveSource, UrlThatNeverAnswersFailsWithinItsTimeout) {
  // A server that accepts connections (the kernel's backlog) and never sends a byte.
  const int server = ::socket(AF_INET, SOCK_STREAM, 0);
  ASSERT_GE(server, 0);
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  addr.sin_port = 0;
  ASSERT_EQ(::bind(server, reinterpret_cast<sockaddr*>(&addr), sizeof addr), 0);
  ASSERT_EQ(::listen(server, 4), 0);
  socklen_t len = sizeof addr;
  ASSERT_EQ(::getsockname(server, reinterpret_cast<sockaddr*>(&addr), &len), 0);
  const std::string url = "http://127.0.0.1:" + std::to_string(ntohs(addr.sin_port)) + "/stream.mjpg";

  const auto start = std::chrono::steady_clock::now();
  const std::string what = input_error(url, 1.0);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  ::close(server);
  EXPECT_NE(what.find(url + ": url did not open within 1 s"), std::string::npos) << what;
  EXPECT_LT(seconds, 6.0) << "the wait is bounded by the timeout (1 s) and a 2 s backstop";
}
