#pragma once
// The ROS tests' own master and node processes: a rosmaster on a free port (so tests never
// meet another master or each other), egotrack_node started as a child with its output in a
// file, and a generated sequence as sensor_msgs/Image messages.

#include <algorithm>
#include <chrono>
#include <csignal>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include <fcntl.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <ros/ros.h>
#include <sensor_msgs/Image.h>

namespace egotrack_ros::test {

namespace fs = std::filesystem;

inline fs::path binary_dir() { return EGOTRACK_BINARY_DIR; }
inline fs::path cli() { return EGOTRACK_CLI; }
inline fs::path node_binary() { return EGOTRACK_NODE; }

inline fs::path scratch(const std::string& name) {
  auto p = binary_dir() / "test-scratch" / "ros" / name;
  fs::remove_all(p);
  fs::create_directories(p);
  return p;
}

inline std::string read_text(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

/// A TCP port nobody listens on now (the kernel's choice for port 0).
inline int free_port() {
  const int s = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  a.sin_port = 0;
  socklen_t len = sizeof a;
  if (s < 0 || ::bind(s, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0 ||
      ::getsockname(s, reinterpret_cast<sockaddr*>(&a), &len) != 0) {
    throw std::runtime_error("free_port: no socket");
  }
  const int port = ntohs(a.sin_port);
  ::close(s);
  return port;
}

/// A child process (argv[0] a path), its stdout and stderr in `log`; interrupted (SIGINT, as
/// Ctrl-C) and reaped when destroyed.
class Child {
 public:
  Child(std::vector<std::string> argv, const fs::path& log) : log_(log) {
    pid_ = ::fork();
    if (pid_ == 0) {
      const int fd = ::open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      ::dup2(fd, 1);
      ::dup2(fd, 2);
      std::vector<char*> args;
      for (auto& a : argv) args.push_back(a.data());
      args.push_back(nullptr);
      ::execv(args[0], args.data());
      std::_Exit(127);
    }
  }
  ~Child() { stop(); }
  Child(const Child&) = delete;
  Child& operator=(const Child&) = delete;

  /// Whether it still runs (false once it has exited; exit_status() then says how).
  bool running() {
    if (pid_ <= 0) return false;
    int status = 0;
    const pid_t r = ::waitpid(pid_, &status, WNOHANG);
    if (r == 0) return true;
    exit_status_ = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    pid_ = -1;
    return false;
  }
  /// Waits up to `timeout` for it to exit; its exit status, or -2 if it still runs.
  int wait_exit(std::chrono::seconds timeout) {
    const auto end = std::chrono::steady_clock::now() + timeout;
    while (running()) {
      if (std::chrono::steady_clock::now() > end) return -2;
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    return exit_status_;
  }
  void stop() {
    if (!running()) return;
    ::kill(pid_, SIGINT);
    if (wait_exit(std::chrono::seconds(5)) == -2) {
      ::kill(pid_, SIGKILL);
      ::waitpid(pid_, nullptr, 0);
      pid_ = -1;
    }
  }
  [[nodiscard]] std::string output() const { return read_text(log_); }

 private:
  fs::path log_;
  pid_t pid_ = -1;
  int exit_status_ = -1;
};

/// The frames of a generated sequence (`egotrack synth`), as the CLI reads them: frame_*.png.
inline std::vector<fs::path> frame_files(const fs::path& dir) {
  std::vector<fs::path> files;
  for (const auto& e : fs::directory_iterator(dir)) {
    if (e.path().extension() == ".png" && e.path().filename().string().rfind("frame_", 0) == 0) files.push_back(e.path());
  }
  std::sort(files.begin(), files.end());
  return files;
}

/// One image file as a bgr8 message stamped `stamp` in `frame_id`.
inline sensor_msgs::ImagePtr image_message(const fs::path& file, ros::Time stamp, const std::string& frame_id) {
  const cv::Mat bgr = cv::imread(file.string(), cv::IMREAD_COLOR);
  auto msg = boost::make_shared<sensor_msgs::Image>();
  msg->header.stamp = stamp;
  msg->header.frame_id = frame_id;
  msg->encoding = "bgr8";
  msg->width = static_cast<std::uint32_t>(bgr.cols);
  msg->height = static_cast<std::uint32_t>(bgr.rows);
  msg->step = static_cast<std::uint32_t>(bgr.cols * 3);
  msg->data.assign(bgr.datastart, bgr.dataend);
  return msg;
}

/// One confirmed track as tracks.jsonl and the node's messages both give it.
struct Box {
  int frame = 0;
  long id = 0;
  double x = 0, y = 0, w = 0, h = 0;
};

/// The confirmed tracks of a tracks.jsonl, frame by frame.
inline std::vector<Box> jsonl_boxes(const fs::path& jsonl) {
  std::vector<Box> boxes;
  std::ifstream in(jsonl);
  std::string line;
  while (std::getline(in, line)) {
    const auto j = nlohmann::json::parse(line);
    for (const auto& t : j["tracks"]) {
      boxes.push_back(Box{j["frame"].get<int>(), t["id"].get<long>(), t["box"][0].get<double>(),
                          t["box"][1].get<double>(), t["box"][2].get<double>(), t["box"][3].get<double>()});
    }
  }
  return boxes;
}

}  // namespace egotrack_ros::test
