// egotrack_node and the rosbag frame source end to end, against a rosmaster of the test's own
// on a free port: the node's tracks equal the CLI's on the same frames (ids and boxes), a bag
// written here gives the same tracks through `egotrack track BAG --topic T`, bad input is
// reported by name while the node keeps running, and a bad parameter is refused at start-up
// with the CLI's message.
#include <gtest/gtest.h>

#include <atomic>
#include <mutex>
#include <optional>

#include <diagnostic_msgs/DiagnosticArray.h>
#include <egotrack_msgs/Detection2DArray.h>
#include <egotrack_msgs/EgoMotion.h>
#include <rosbag/bag.h>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/Imu.h>
#include <visualization_msgs/MarkerArray.h>

#include "ros_fixture.hpp"

using namespace egotrack_ros::test;

namespace {

std::string g_master_uri;

// The master for the whole run; its logs stay in the scratch folder (ROS_HOME).
class MasterEnvironment : public ::testing::Environment {
 public:
  void SetUp() override {
    const fs::path home = scratch("ros_home");
    ::setenv("ROS_HOME", home.c_str(), 1);
    ::setenv("ROS_LOG_DIR", (home / "log").c_str(), 1);
    const int port = free_port();
    g_master_uri = "http://127.0.0.1:" + std::to_string(port) + "/";
    ::setenv("ROS_MASTER_URI", g_master_uri.c_str(), 1);
    ::setenv("ROS_IP", "127.0.0.1", 1);
    master_ = std::make_unique<Child>(std::vector<std::string>{"/usr/bin/rosmaster", "--core", "-p", std::to_string(port)},
                                      home / "master.log");
    int argc = 0;
    ros::init(argc, nullptr, "egotrack_test", ros::init_options::NoSigintHandler | ros::init_options::AnonymousName);
    const auto end = std::chrono::steady_clock::now() + std::chrono::seconds(30);
    while (!ros::master::check()) {
      if (std::chrono::steady_clock::now() > end || !master_->running()) {
        FAIL() << "rosmaster did not start on port " << port << ": " << master_->output();
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
    ros::start();
    spinner_ = std::make_unique<ros::AsyncSpinner>(2);
    spinner_->start();
  }
  void TearDown() override {
    spinner_.reset();
    ros::shutdown();
    master_.reset();
  }

 private:
  std::unique_ptr<Child> master_;
  std::unique_ptr<ros::AsyncSpinner> spinner_;
};

[[maybe_unused]] const auto* const g_env = ::testing::AddGlobalTestEnvironment(new MasterEnvironment);

std::string run(const std::string& command, int* status = nullptr) {
  std::string text;
  FILE* pipe = popen((command + " 2>&1").c_str(), "r");
  char buffer[4096];
  while (pipe && std::fgets(buffer, sizeof buffer, pipe)) text += buffer;
  const int s = pipe ? pclose(pipe) : -1;
  if (status) *status = WIFEXITED(s) ? WEXITSTATUS(s) : -1;
  return text;
}

// A generated sequence and the CLI's tracks on it, made once.
struct Reference {
  fs::path frames_dir;
  std::vector<fs::path> frames;
  std::vector<Box> boxes;
};

const Reference& reference() {
  static const Reference ref = [] {
    Reference r;
    const fs::path dir = scratch("sequence");
    r.frames_dir = dir / "frames";
    int status = 0;
    const std::string out =
        run(cli().string() + " synth " + r.frames_dir.string() + " --frames 30 --size 320x240 --seed 5 --quiet", &status);
    if (status != 0) throw std::runtime_error("egotrack synth failed: " + out);
    r.frames = frame_files(r.frames_dir);
    const std::string track = run(cli().string() + " track " + r.frames_dir.string() + " -o " + (dir / "cli").string() +
                                      " --no-video --quiet",
                                  &status);
    if (status != 0) throw std::runtime_error("egotrack track failed: " + track);
    r.boxes = jsonl_boxes(dir / "cli" / "tracks.jsonl");
    return r;
  }();
  return ref;
}

// egotrack_node under `name`, with its private parameters set first.
std::unique_ptr<Child> start_node(const std::string& name, const std::vector<std::pair<std::string, XmlRpc::XmlRpcValue>>& params = {}) {
  for (const auto& [key, value] : params) ros::param::set("/" + name + "/" + key, value);
  return std::make_unique<Child>(std::vector<std::string>{node_binary().string(), "__name:=" + name},
                                 scratch("logs_" + name) / "node.log");
}

// What comes back from a node: tracks, ego-motion, diagnostics.
struct Listener {
  std::mutex m;
  std::vector<egotrack_msgs::Detection2DArray> tracks;
  std::vector<egotrack_msgs::EgoMotion> ego;
  std::optional<diagnostic_msgs::DiagnosticStatus> diagnostics;
  ros::NodeHandle nh;
  ros::Subscriber tracks_sub = nh.subscribe<egotrack_msgs::Detection2DArray>(
      "/tracks", 100, [this](const egotrack_msgs::Detection2DArray::ConstPtr& msg) {
        std::lock_guard lock(m);
        tracks.push_back(*msg);
      });
  ros::Subscriber ego_sub =
      nh.subscribe<egotrack_msgs::EgoMotion>("/ego_motion", 100, [this](const egotrack_msgs::EgoMotion::ConstPtr& msg) {
        std::lock_guard lock(m);
        ego.push_back(*msg);
      });
  ros::Subscriber diag_sub = nh.subscribe<diagnostic_msgs::DiagnosticArray>(
      "/diagnostics", 10, [this](const diagnostic_msgs::DiagnosticArray::ConstPtr& msg) {
        std::lock_guard lock(m);
        if (!msg->status.empty()) diagnostics = msg->status[0];
      });

  std::size_t track_count() {
    std::lock_guard lock(m);
    return tracks.size();
  }
  // Waits for the tracks message stamped `stamp`.
  std::optional<egotrack_msgs::Detection2DArray> wait_tracks(ros::Time stamp, double timeout = 20.0) {
    const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout);
    while (std::chrono::steady_clock::now() < end) {
      {
        std::lock_guard lock(m);
        for (const auto& t : tracks) {
          if (t.header.stamp == stamp) return t;
        }
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
    }
    return std::nullopt;
  }
  std::string diagnostic(const std::string& key) {
    std::lock_guard lock(m);
    if (!diagnostics) return {};
    for (const auto& kv : diagnostics->values) {
      if (kv.key == key) return kv.value;
    }
    return {};
  }
};

// Waits until `pub` has a subscriber and `sub` its publisher (the node is up and connected).
bool wait_connected(const ros::Publisher& pub, const ros::Subscriber& sub, Child& node, double timeout = 30.0) {
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout);
  while (pub.getNumSubscribers() == 0 || sub.getNumPublishers() == 0) {
    if (std::chrono::steady_clock::now() > end || !node.running()) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return true;
}

// A node under `name` (private parameters `params`), what comes back from it, and an image
// publisher (`queue` deep).
struct Session {
  std::unique_ptr<Child> node;
  Listener listen;
  ros::NodeHandle nh;
  ros::Publisher pub;
  Session(const std::string& name, const std::vector<std::pair<std::string, XmlRpc::XmlRpcValue>>& params, int queue)
      : node(start_node(name, params)), pub(nh.advertise<sensor_msgs::Image>("/image", queue)) {}
  // Waits until the node has subscribed to the images and the listener hears its tracks.
  bool connected() { return wait_connected(pub, listen.tracks_sub, *node); }
};


bool wait_output(Child& node, const std::string& text, double timeout = 20.0) {
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout);
  while (std::chrono::steady_clock::now() < end) {
    if (node.output().find(text) != std::string::npos) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return false;
}

// A camera_info for width x height images with focal length f, centred; latched, given time to arrive.
void publish_camera_info(const ros::Publisher& pub, unsigned width, unsigned height, double f) {
  sensor_msgs::CameraInfo info;
  info.width = width;
  info.height = height;
  info.K = {f, 0, width / 2.0, 0, f, height / 2.0, 0, 0, 1};
  pub.publish(info);
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
}

ros::Time stamp_of(std::size_t i) { return ros::Time(1000.0 + static_cast<double>(i) / 30.0); }

std::vector<Box> boxes_of(const egotrack_msgs::Detection2DArray& msg, int frame) {
  std::vector<Box> out;
  for (const auto& d : msg.detections) {
    out.push_back(Box{frame, std::stol(d.tracking_id), d.bbox.center.x - d.bbox.size_x / 2,
                      d.bbox.center.y - d.bbox.size_y / 2, d.bbox.size_x, d.bbox.size_y});
  }
  return out;
}

void expect_same_boxes(const std::vector<Box>& got, const std::vector<Box>& want) {
  ASSERT_EQ(got.size(), want.size());
  for (std::size_t i = 0; i < got.size(); ++i) {
    EXPECT_EQ(got[i].frame, want[i].frame) << i;
    EXPECT_EQ(got[i].id, want[i].id) << "frame " << want[i].frame;
    EXPECT_NEAR(got[i].x, want[i].x, 1e-9) << "frame " << want[i].frame;
    EXPECT_NEAR(got[i].y, want[i].y, 1e-9) << "frame " << want[i].frame;
    EXPECT_NEAR(got[i].w, want[i].w, 1e-9) << "frame " << want[i].frame;
    EXPECT_NEAR(got[i].h, want[i].h, 1e-9) << "frame " << want[i].frame;
  }
}

}  // namespace

TEST(EgotrackNode, TracksEqualTheCliWhenNothingIsDropped) {
  const Reference& ref = reference();
  ASSERT_EQ(ref.frames.size(), 30U);
  ASSERT_FALSE(ref.boxes.empty()) << "the sequence must give confirmed tracks for the comparison to mean anything";

  Session session("egotrack_equal", {}, 30);
  auto& [node, listen, nh, pub] = session;
  ASSERT_TRUE(session.connected()) << node->output();

  std::vector<Box> got;
  for (std::size_t i = 0; i < ref.frames.size(); ++i) {
    // One at a time, each after the previous one's answer: nothing is dropped.
    pub.publish(image_message(ref.frames[i], stamp_of(i), "camera_optical"));
    const auto msg = listen.wait_tracks(stamp_of(i));
    ASSERT_TRUE(msg) << "no tracks for frame " << i + 1 << ":\n" << node->output();
    EXPECT_EQ(msg->header.frame_id, "camera_optical");
    for (const auto& d : msg->detections) {
      EXPECT_EQ(d.header.stamp, stamp_of(i));
      ASSERT_EQ(d.results.size(), 1U);
    }
    const auto b = boxes_of(*msg, static_cast<int>(i) + 1);
    got.insert(got.end(), b.begin(), b.end());
  }
  expect_same_boxes(got, ref.boxes);
  {
    std::lock_guard lock(listen.m);
    ASSERT_EQ(listen.ego.size(), ref.frames.size() - 1);  // every frame but the first
    EXPECT_EQ(listen.ego.back().header.stamp, stamp_of(ref.frames.size() - 1));
    EXPECT_EQ(listen.ego.back().previous_stamp, stamp_of(ref.frames.size() - 2));
    EXPECT_EQ(listen.ego.back().dropped, 0U);
  }
  EXPECT_TRUE(node->running());
}

TEST(EgotrackNode, ReportsDropsWhenImagesComeFasterThanItWorks) {
  const Reference& ref = reference();
  Session session("egotrack_drops", {}, 100);
  auto& [node, listen, nh, pub] = session;
  ASSERT_TRUE(session.connected()) << node->output();
  // Everything at once: the node keeps the newest waiting image and counts the others.
  for (int round = 0; round < 3; ++round) {
    for (std::size_t i = 0; i < ref.frames.size(); ++i) {
      pub.publish(image_message(ref.frames[i], stamp_of(round * 100 + i), "camera"));
    }
  }
  // The newest image is always processed; then the counters settle.
  ASSERT_TRUE(listen.wait_tracks(stamp_of(2 * 100 + ref.frames.size() - 1))) << node->output();
  const auto end = std::chrono::steady_clock::now() + std::chrono::seconds(10);
  while (listen.diagnostic("processed") != std::to_string(listen.track_count()) &&
         std::chrono::steady_clock::now() < end) {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  ASSERT_EQ(listen.diagnostic("processed"), std::to_string(listen.track_count())) << node->output();
  const long received = std::stol(listen.diagnostic("received"));
  const long dropped = std::stol(listen.diagnostic("dropped"));
  const long processed = std::stol(listen.diagnostic("processed"));
  EXPECT_LE(received, 90);
  EXPECT_GT(dropped, 0);
  EXPECT_EQ(dropped + processed, received);
  EXPECT_TRUE(wait_output(*node, "egotrack_node: dropped")) << node->output();
  EXPECT_TRUE(node->running());
}

TEST(EgotrackNode, BadInputIsNamedAndTheNodeKeepsRunning) {
  const Reference& ref = reference();
  Session session("egotrack_bad_input", {}, 10);
  auto& [node, listen, nh, pub] = session;
  ros::Publisher info_pub = nh.advertise<sensor_msgs::CameraInfo>("/camera_info", 10, true);
  ASSERT_TRUE(session.connected()) << node->output();
  std::size_t n = 0;
  auto send_good = [&](std::size_t frame) {
    const ros::Time t = stamp_of(n++);
    pub.publish(image_message(ref.frames[frame], t, "camera"));
    return listen.wait_tracks(t).has_value();
  };
  ASSERT_TRUE(send_good(0));
  ASSERT_TRUE(send_good(1));

  // 16-bit depth: skipped, named.
  auto depth = boost::make_shared<sensor_msgs::Image>();
  depth->header.stamp = stamp_of(n++);
  depth->encoding = "16UC1";
  depth->width = 320;
  depth->height = 240;
  depth->step = 640;
  depth->data.assign(640 * 240, 0);
  pub.publish(depth);
  EXPECT_TRUE(wait_output(*node, "image encoding '16UC1' cannot be read")) << node->output();
  EXPECT_TRUE(send_good(2)) << node->output();

  // Too few bytes for its size: skipped, named.
  auto short_msg = image_message(ref.frames[3], stamp_of(n++), "camera");
  short_msg->data.resize(100);
  pub.publish(short_msg);
  EXPECT_TRUE(wait_output(*node, "image data holds 100 bytes")) << node->output();

  // A size change mid-stream: the tracker starts afresh on the new size.
  {
    const cv::Mat big = cv::imread(ref.frames[4].string());
    cv::Mat small;
    cv::resize(big, small, cv::Size(200, 150));
    const fs::path file = scratch("bad_input") / "small.png";
    cv::imwrite(file.string(), small);
    const ros::Time t = stamp_of(n++);
    pub.publish(image_message(file, t, "camera"));
    EXPECT_TRUE(listen.wait_tracks(t)) << node->output();
    EXPECT_TRUE(wait_output(*node, "image size changed from 320x240 to 200x150")) << node->output();
  }
  EXPECT_TRUE(send_good(5)) << node->output();  // and back: another reset, still answering

  // A camera_info for other images: ignored, named.
  publish_camera_info(info_pub, 640, 480, 500);
  EXPECT_TRUE(send_good(6)) << node->output();
  EXPECT_TRUE(wait_output(*node, "camera_info is for 640x480 images, but /image is 320x240")) << node->output();
  EXPECT_TRUE(send_good(7)) << node->output();
  EXPECT_TRUE(node->running()) << node->output();
}

TEST(EgotrackNode, BadParameterIsRefusedWithTheCliMessage) {
  const Reference& ref = reference();
  struct Case {
    std::string param, set;
    XmlRpc::XmlRpcValue value;
  };
  const std::vector<Case> cases{{"filter/n_max", "filter.n_max=-5", XmlRpc::XmlRpcValue(-5)},
                                {"filter/n_maxx", "filter.n_maxx=5", XmlRpc::XmlRpcValue(5)},
                                {"ego/kind", "ego.kind=nope", XmlRpc::XmlRpcValue(std::string("nope"))}};
  int k = 0;
  for (const Case& c : cases) {
    int status = 0;
    const std::string cli_text = run(cli().string() + " track " + ref.frames_dir.string() + " -o " +
                                         scratch("bad_param_cli").string() + " --no-video --quiet --set " + c.set,
                                     &status);
    ASSERT_NE(status, 0) << cli_text;
    const auto at = cli_text.find("error: ");
    ASSERT_NE(at, std::string::npos) << cli_text;
    std::string message = cli_text.substr(at + 7);
    message = message.substr(0, message.find('\n'));
    // The program names its --set where the value was refused; the node, its parameter.
    if (message.rfind("--set: ", 0) == 0) message = "~" + c.param + ": " + message.substr(7);
    auto node = start_node("egotrack_bad_param_" + std::to_string(k++), {{c.param, c.value}});
    EXPECT_EQ(node->wait_exit(std::chrono::seconds(30)), 2) << node->output();
    EXPECT_NE(node->output().find("egotrack_node: error: " + message), std::string::npos)
        << "CLI: " << message << "\nnode: " << node->output();
    ros::param::del("/egotrack_bad_param_" + std::to_string(k - 1));
  }
}

TEST(EgotrackNode, OverlayAndMarkersComeWhenSubscribed) {
  const Reference& ref = reference();
  Session session("egotrack_overlay", {}, 30);
  auto& [node, listen, nh, pub] = session;
  std::mutex m;
  std::vector<sensor_msgs::Image> overlays;
  std::vector<visualization_msgs::MarkerArray> markers;
  ros::Subscriber overlay_sub = nh.subscribe<sensor_msgs::Image>("/overlay", 50, [&](const sensor_msgs::Image::ConstPtr& msg) {
    std::lock_guard lock(m);
    overlays.push_back(*msg);
  });
  ros::Subscriber marker_sub =
      nh.subscribe<visualization_msgs::MarkerArray>("/markers", 50, [&](const visualization_msgs::MarkerArray::ConstPtr& msg) {
        std::lock_guard lock(m);
        markers.push_back(*msg);
      });
  ASSERT_TRUE(session.connected()) << node->output();
  ASSERT_TRUE(wait_connected(pub, overlay_sub, *node)) << node->output();
  ASSERT_TRUE(wait_connected(pub, marker_sub, *node)) << node->output();
  std::size_t confirmed = 0;
  for (std::size_t i = 0; i < ref.frames.size(); ++i) {
    pub.publish(image_message(ref.frames[i], stamp_of(i), "camera_optical"));
    const auto msg = listen.wait_tracks(stamp_of(i));
    ASSERT_TRUE(msg) << node->output();
    confirmed += msg->detections.size();
  }
  ASSERT_GT(confirmed, 0U);
  const auto end = std::chrono::steady_clock::now() + std::chrono::seconds(10);
  while (std::chrono::steady_clock::now() < end) {
    {
      std::lock_guard lock(m);
      if (overlays.size() == ref.frames.size() && markers.size() == ref.frames.size()) break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  std::lock_guard lock(m);
  ASSERT_EQ(overlays.size(), ref.frames.size());
  ASSERT_EQ(markers.size(), ref.frames.size());
  std::size_t boxes = 0;
  for (std::size_t i = 0; i < ref.frames.size(); ++i) {
    EXPECT_EQ(overlays[i].header.stamp, stamp_of(i));
    EXPECT_EQ(overlays[i].header.frame_id, "camera_optical");
    EXPECT_EQ(overlays[i].encoding, "bgr8");
    EXPECT_GE(overlays[i].width, 320U);
    EXPECT_EQ(overlays[i].data.size(), static_cast<std::size_t>(overlays[i].step) * overlays[i].height);
    ASSERT_FALSE(markers[i].markers.empty());
    EXPECT_EQ(markers[i].markers[0].action, visualization_msgs::Marker::DELETEALL);
    for (const auto& mk : markers[i].markers) {
      EXPECT_EQ(mk.header.frame_id, "camera_optical");
      if (mk.type == visualization_msgs::Marker::LINE_STRIP) ++boxes;
    }
  }
  EXPECT_EQ(boxes, confirmed);  // one box per confirmed track
}

TEST(EgotrackNode, EpipolarWithCameraInfoAndImuKeepsAnswering) {
  const Reference& ref = reference();
  Session session("egotrack_epipolar", {{"ego/kind", XmlRpc::XmlRpcValue(std::string("epipolar"))}}, 30);
  auto& [node, listen, nh, pub] = session;
  ros::Publisher info_pub = nh.advertise<sensor_msgs::CameraInfo>("/camera_info", 10, true);
  ros::Publisher imu_pub = nh.advertise<sensor_msgs::Imu>("/imu", 1000);
  ASSERT_TRUE(session.connected()) << node->output();
  while (info_pub.getNumSubscribers() == 0 || imu_pub.getNumSubscribers() == 0) {
    ASSERT_TRUE(node->running()) << node->output();
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  publish_camera_info(info_pub, 320, 240, 300);
  for (std::size_t i = 0; i < 10; ++i) {
    // A still gyroscope at 300 Hz up to this frame's stamp.
    for (int k = 0; k < 10; ++k) {
      sensor_msgs::Imu imu;
      imu.header.stamp = stamp_of(i) - ros::Duration((10 - k) / 300.0);
      imu_pub.publish(imu);
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    pub.publish(image_message(ref.frames[i], stamp_of(i), "camera"));
    ASSERT_TRUE(listen.wait_tracks(stamp_of(i))) << node->output();
  }
  EXPECT_TRUE(wait_output(*node, "/camera_info fits the images (fx 300.0, fy 300.0)")) << node->output();
  EXPECT_EQ(node->output().find("ERROR"), std::string::npos) << node->output();
  EXPECT_NE(node->output().find("estimator epipolar"), std::string::npos) << node->output();
  EXPECT_TRUE(node->running());
}

TEST(RosbagSource, ABagReadBackGivesTheCliTracks) {
  const Reference& ref = reference();
  const fs::path dir = scratch("bag");
  const fs::path bag_path = dir / "run.bag";
  {
    rosbag::Bag bag(bag_path.string(), rosbag::bagmode::Write);
    for (std::size_t i = 0; i < ref.frames.size(); ++i) {
      bag.write("/camera/image_raw", stamp_of(i), image_message(ref.frames[i], stamp_of(i), "camera"));
    }
    sensor_msgs::CameraInfo info;
    bag.write("/camera/camera_info", stamp_of(0), info);
  }
  int status = 0;
  const std::string out = run(cli().string() + " track " + bag_path.string() + " --topic /camera/image_raw -o " +
                                  (dir / "out").string() + " --no-video --quiet",
                              &status);
  ASSERT_EQ(status, 0) << out;
  expect_same_boxes(jsonl_boxes(dir / "out" / "tracks.jsonl"), ref.boxes);
  // The frames carry the messages' stamps.
  std::ifstream in(dir / "out" / "tracks.jsonl");
  std::string line;
  std::size_t i = 0;
  while (std::getline(in, line)) {
    EXPECT_NEAR(nlohmann::json::parse(line)["time"].get<double>(), stamp_of(i).toSec(), 1e-6) << i;
    ++i;
  }
  EXPECT_EQ(i, ref.frames.size());

  // Without --topic, or with one the bag lacks: an error naming the bag and its image topics.
  const std::string no_topic = run(cli().string() + " track " + bag_path.string() + " --no-video --quiet", &status);
  EXPECT_NE(status, 0);
  EXPECT_NE(no_topic.find("name its image topic with --topic (sensor_msgs/Image topics: /camera/image_raw)"),
            std::string::npos)
      << no_topic;
  const std::string wrong = run(cli().string() + " track " + bag_path.string() + " --topic /nope --no-video --quiet", &status);
  EXPECT_NE(status, 0);
  EXPECT_NE(wrong.find("no topic '/nope' in the bag"), std::string::npos) << wrong;
  const std::string info_topic =
      run(cli().string() + " track " + bag_path.string() + " --topic /camera/camera_info --no-video --quiet", &status);
  EXPECT_NE(status, 0);
  EXPECT_NE(info_topic.find("holds sensor_msgs/CameraInfo, not sensor_msgs/Image"), std::string::npos) << info_topic;
}
