// Why bear02 splits at half size (issue 13's size gap; docs/tracking.md, "The band a body
// uncovers"): a report, not a check (disabled; it needs ../shared/data). For three annotated
// frames it runs the default tracker over the frame before and the frame itself at 640x360 and
// at 320x180 (INTER_AREA, as a smaller input would be), and measures on the bear's body (the
// middle 60 % of its box's width, the upper-middle 45 % of its height: fur, not legs or
// ground) the 5x5 mean residual of the compensated pair and the share of pixels that some
// shift within 4 px explains at least twice as well as no shift (the clusters' motion test).
//   build/bin/test_texture_report --gtest_also_run_disabled_tests
#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>
#include <map>
#include <sstream>

#include <fmt/format.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "egotrack/tracker.hpp"
#include "test_support.hpp"

using namespace egotrack;

namespace {

std::map<int, cv::Rect2d> read_boxes(const std::filesystem::path& gt) {
  std::map<int, cv::Rect2d> out;
  std::ifstream in(gt);
  std::string line;
  while (std::getline(in, line)) {
    std::replace(line.begin(), line.end(), ',', ' ');
    std::istringstream row(line);
    int frame = 0, id = 0;
    double x = 0, y = 0, w = 0, h = 0;
    if (row >> frame >> id >> x >> y >> w >> h) out[frame] = {x, y, w, h};
  }
  return out;
}

}  // namespace

TEST(EvidenceReport, DISABLED_BearBodyResidualAtTwoSizes) {
  const auto dir = test::shared_data_dir() / "fbms-bear02";
  if (!std::filesystem::exists(dir / "gt.txt")) GTEST_SKIP() << "needs ../shared/data/fbms-bear02";
  const auto boxes = read_boxes(dir / "gt.txt");
  for (const int target : {140, 160, 180}) {
    for (const cv::Size size : {cv::Size(640, 360), cv::Size(320, 180)}) {
      TrackerConfig config;
      config.threads = 1;
      Tracker tracker(config);
      const MotionEvidence* ev = nullptr;
      for (int i = target - 1; i <= target; ++i) {
        const cv::Mat img = cv::imread((dir / fmt::format("bear02_{:04d}.jpg", i)).string());
        ASSERT_FALSE(img.empty());
        Frame f;
        f.index = i;
        cv::resize(img, f.color, size, 0, 0, cv::INTER_AREA);
        cv::cvtColor(f.color, f.gray, cv::COLOR_BGR2GRAY);
        ev = tracker.process(f).evidence;
      }
      ASSERT_NE(ev, nullptr);
      const double k = size.width / 640.0;
      const cv::Rect2d b = boxes.at(target);
      const cv::Rect body = cv::Rect(cv::Point(static_cast<int>((b.x + 0.2 * b.width) * k),
                                               static_cast<int>((b.y + 0.15 * b.height) * k)),
                                     cv::Size(static_cast<int>(0.6 * b.width * k), static_cast<int>(0.45 * b.height * k))) &
                            cv::Rect(cv::Point(), size);
      cv::Mat still, still5;
      cv::absdiff(ev->current, ev->warped_prev, still);
      cv::boxFilter(still, still5, CV_32F, {5, 5});
      cv::Mat best(size, CV_32F, cv::Scalar(1e9));
      for (int dy = -4; dy <= 4; ++dy) {
        for (int dx = -4; dx <= 4; ++dx) {
          cv::Mat shifted, d, d5;
          cv::warpAffine(ev->warped_prev, shifted, cv::Matx23d(1, 0, dx, 0, 1, dy), size, cv::INTER_NEAREST,
                         cv::BORDER_REPLICATE);
          cv::absdiff(ev->current, shifted, d);
          cv::boxFilter(d, d5, CV_32F, {5, 5});
          best = cv::min(best, d5);
        }
      }
      double sum = 0;
      int explained = 0;
      for (int y = body.y; y < body.y + body.height; ++y) {
        for (int x = body.x; x < body.x + body.width; ++x) {
          const float s = still5.at<float>(y, x);
          sum += s;
          explained += s > 1.0f && best.at<float>(y, x) < 0.5f * s ? 1 : 0;
        }
      }
      const double n = body.area();
      std::printf("frame %d at %dx%d: body %d px, mean 5x5 residual %.2f grey levels, moving by the motion test %.2f\n",
                  target, size.width, size.height, body.area(), sum / n, explained / n);
    }
  }
}
