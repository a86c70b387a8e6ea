#include "egotrack_ros/bag_source.hpp"

#include <algorithm>
#include <optional>

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <rosbag/bag.h>
#include <rosbag/view.h>
#include <sensor_msgs/Image.h>

#include "egotrack/core/error.hpp"
#include "image_convert.hpp"

namespace egotrack_ros {

namespace {

constexpr const char* kImageType = "sensor_msgs/Image";

void open(rosbag::Bag& bag, const std::filesystem::path& path) {
  try {
    bag.open(path.string(), rosbag::bagmode::Read);
  } catch (const rosbag::BagException& e) {
    throw egotrack::InputError(fmt::format("{}: cannot open rosbag: {}", path.string(), e.what()));
  }
}

std::vector<std::string> image_topics(rosbag::Bag& bag) {
  rosbag::View all(bag);
  std::vector<std::string> topics;
  for (const rosbag::ConnectionInfo* c : all.getConnections()) {
    if (c->datatype == kImageType && std::find(topics.begin(), topics.end(), c->topic) == topics.end()) {
      topics.push_back(c->topic);
    }
  }
  std::sort(topics.begin(), topics.end());
  return topics;
}

class BagTopicSource final : public egotrack::ImageSource {
 public:
  BagTopicSource(const std::filesystem::path& path, const std::string& topic) : path_(path), topic_(topic) {
    open(bag_, path);
    view_.emplace(bag_, rosbag::TopicQuery(topic));
    const auto connections = view_->getConnections();
    if (connections.empty()) {
      const auto topics = image_topics(bag_);
      throw egotrack::InputError(fmt::format("{}: no topic '{}' in the bag (its {} topics: {})", path.string(), topic,
                                             kImageType, topics.empty() ? "none" : fmt::format("{}", fmt::join(topics, ", "))));
    }
    for (const rosbag::ConnectionInfo* c : connections) {
      if (c->datatype != kImageType) {
        throw egotrack::InputError(
            fmt::format("{}: topic '{}' holds {}, not {}", path.string(), topic, c->datatype, kImageType));
      }
    }
    count_ = static_cast<int>(view_->size());
    const double span = (view_->getEndTime() - view_->getBeginTime()).toSec();
    if (count_ > 1 && span > 0) fps_ = (count_ - 1) / span;
    it_ = view_->begin();
  }

  bool read(egotrack::SourceImage& out) override {
    if (it_ == view_->end()) return false;
    const rosbag::MessageInstance& m = *it_;
    ++position_;
    out.source = fmt::format("{}:{} #{}", path_.string(), topic_, position_);
    out.problem.clear();
    const sensor_msgs::Image::ConstPtr image = m.instantiate<sensor_msgs::Image>();
    ++it_;
    if (!image) {
      out.color.release();
      out.problem = fmt::format("not a {} message", kImageType);
      return true;
    }
    const ros::Time stamp = image->header.stamp.isZero() ? m.getTime() : image->header.stamp;
    out.stamp = stamp.toSec();
    out.problem = to_bgr(*image, out.color);
    if (!out.problem.empty()) out.color.release();
    return true;
  }

  bool skip() override {
    if (it_ == view_->end()) return false;
    ++it_;
    ++position_;
    return true;
  }

  [[nodiscard]] int count() const override { return count_; }
  [[nodiscard]] double fps() const override { return fps_; }

 private:
  std::filesystem::path path_;
  std::string topic_;
  rosbag::Bag bag_;
  std::optional<rosbag::View> view_;
  rosbag::View::iterator it_;
  int count_ = 0;
  int position_ = 0;
  double fps_ = 0.0;
};

}  // namespace

std::unique_ptr<egotrack::ImageSource> open_bag_topic(const std::filesystem::path& bag, const std::string& topic) {
  return std::make_unique<BagTopicSource>(bag, topic);
}

std::vector<std::string> bag_image_topics(const std::filesystem::path& path) {
  rosbag::Bag bag;
  open(bag, path);
  return image_topics(bag);
}

}  // namespace egotrack_ros
