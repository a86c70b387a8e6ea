// egotrack_ros_rate: publishes a folder of frames on `image` at a fixed rate (looping) for a
// while, then prints what egotrack_node's diagnostics say it received, processed and dropped
// (docs/ros/measure_rate.sh runs it against a node pinned to one core; docs/ros.md has the
// numbers). Timing lives here, never in a test's pass/fail.
//
//   egotrack_ros_rate FRAMES_DIR [RATE_HZ=30] [SECONDS=20]
// FRAMES_DIR: its .png and .jpg files in name order (a synth folder, a dataset's img1/).
#include <cstdio>
#include <mutex>
#include <optional>
#include <string>

#include <diagnostic_msgs/DiagnosticArray.h>
#include <egotrack_msgs/Detection2DArray.h>
#include <ros/ros.h>

#include "ros_fixture.hpp"

using namespace egotrack_ros::test;

namespace {

std::vector<fs::path> image_files(const fs::path& dir) {
  std::vector<fs::path> files;
  for (const auto& e : fs::directory_iterator(dir)) {
    const auto ext = e.path().extension();
    if (ext == ".png" || ext == ".jpg") files.push_back(e.path());
  }
  std::sort(files.begin(), files.end());
  return files;
}

}  // namespace

int main(int argc, char** argv) {
  ros::init(argc, argv, "egotrack_ros_rate", ros::init_options::AnonymousName);
  if (argc < 2) {
    std::fprintf(stderr, "usage: egotrack_ros_rate FRAMES_DIR [RATE_HZ=30] [SECONDS=20]\n");
    return 2;
  }
  const auto frames = image_files(argv[1]);
  const double rate = argc > 2 ? std::stod(argv[2]) : 30.0;
  const double seconds = argc > 3 ? std::stod(argv[3]) : 20.0;
  if (frames.empty() || !(rate > 0) || !(seconds > 0)) {
    std::fprintf(stderr, "egotrack_ros_rate: no .png or .jpg in %s, or a bad rate / duration\n", argv[1]);
    return 2;
  }
  ros::NodeHandle nh;
  std::mutex m;
  std::optional<diagnostic_msgs::DiagnosticStatus> status;
  long answers = 0;
  ros::Subscriber diag = nh.subscribe<diagnostic_msgs::DiagnosticArray>(
      "diagnostics", 10, [&](const diagnostic_msgs::DiagnosticArray::ConstPtr& msg) {
        std::lock_guard lock(m);
        if (!msg->status.empty()) status = msg->status[0];
      });
  ros::Subscriber tracks = nh.subscribe<egotrack_msgs::Detection2DArray>(
      "tracks", 10, [&](const egotrack_msgs::Detection2DArray::ConstPtr&) {
        std::lock_guard lock(m);
        ++answers;
      });
  ros::Publisher pub = nh.advertise<sensor_msgs::Image>("image", 2);
  ros::AsyncSpinner spinner(1);
  spinner.start();
  while (ros::ok() && (pub.getNumSubscribers() == 0 || tracks.getNumPublishers() == 0)) ros::Duration(0.05).sleep();

  // The images decoded once, so that the publisher's own cost does not count.
  std::vector<sensor_msgs::ImagePtr> images;
  for (const auto& f : frames) images.push_back(image_message(f, ros::Time(0), "camera"));
  ros::Rate r(rate);
  const ros::WallTime start = ros::WallTime::now();
  long sent = 0;
  while (ros::ok() && (ros::WallTime::now() - start).toSec() < seconds) {
    auto msg = boost::make_shared<sensor_msgs::Image>(*images[static_cast<std::size_t>(sent) % images.size()]);
    msg->header.stamp = ros::Time::now();
    msg->header.seq = static_cast<std::uint32_t>(sent);
    pub.publish(msg);
    ++sent;
    r.sleep();
  }
  const double elapsed = (ros::WallTime::now() - start).toSec();
  ros::Duration(2.5).sleep();  // the last frames and a diagnostics message after them
  std::lock_guard lock(m);
  std::printf("sent %ld images of %ux%u in %.1f s (%.1f Hz); %ld tracks messages came back\n", sent,
              images.front()->width, images.front()->height, elapsed, sent / elapsed, answers);
  if (status) {
    std::printf("node diagnostics: %s\n", status->message.c_str());
    for (const auto& kv : status->values) std::printf("  %s: %s\n", kv.key.c_str(), kv.value.c_str());
  }
  return 0;
}
