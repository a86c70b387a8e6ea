// Why bear02 splits at half size (issue 13's size gap; docs/tracking.md, "The band a body
// uncovers"): a report, not a check (disabled; it needs ../shared/data). For three annotated
// frames it runs the default tracker over the frame before and the frame itself at 640x360 and
// at 320x180 (INTER_AREA, as a smaller input would be), and measures on the bear's body (the
// middle 60 % of its box's width, the upper-middle 45 % of its height: fur, not legs or
// ground) the 5x5 mean residual of the compensated pair and the share of pixels that some
// shift within 4 px explains at least twice as well as no shift (the clusters' motion test).
// A second report bounds what a finer shift or a larger patch could label there: per patch
// size and shift step (integers, or half pixels, bilinear), the share the ratio test and the
// 3-sigma significance test (noise from the frame's median residual) pass with the best shift
// per pixel, on the body and on a strip of ground under the bear (what they would wrongly label).
//   build/bin/test_texture_report --gtest_also_run_disabled_tests
#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>
#include <functional>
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

// The bear's body: the middle 60 % of its annotated box's width, the upper-middle 45 % of its
// height (fur, not legs or ground), at `size`.
cv::Rect body_box(const std::map<int, cv::Rect2d>& boxes, int target, cv::Size size) {
  const double k = size.width / 640.0;
  const cv::Rect2d b = boxes.at(target);
  return cv::Rect(cv::Point(static_cast<int>((b.x + 0.2 * b.width) * k), static_cast<int>((b.y + 0.15 * b.height) * k)),
                  cv::Size(static_cast<int>(0.6 * b.width * k), static_cast<int>(0.45 * b.height * k))) &
         cv::Rect(cv::Point(), size);
}

// A strip of ground under the bear: what the tests would label there is wrong.
cv::Rect ground_strip(cv::Size size) {
  return {0, static_cast<int>(0.92 * size.height), size.width, static_cast<int>(0.07 * size.height)};
}

// Per pixel, the least patch x patch box filter (normalised: mean, else sum) of
// |cur - src shifted by (dx, dy)| over the shifts within `radius` in steps of `step` (bilinear).
cv::Mat best_shift_residual(const cv::Mat& cur, const cv::Mat& src, int radius, double step, int patch, bool normalise) {
  cv::Mat best(cur.size(), CV_32F, cv::Scalar(1e9));
  for (double dy = -radius; dy <= radius; dy += step) {
    for (double dx = -radius; dx <= radius; dx += step) {
      cv::Mat shifted, d, d_box;
      cv::warpAffine(src, shifted, cv::Matx23d(1, 0, dx, 0, 1, dy), cur.size(), cv::INTER_LINEAR, cv::BORDER_REPLICATE);
      cv::absdiff(cur, shifted, d);
      cv::boxFilter(d, d_box, CV_32F, {patch, patch}, {-1, -1}, normalise);
      best = cv::min(best, d_box);
    }
  }
  return best;
}

// The clusters' significance margin: 3 sd of a difference of two n-pixel sums under noise
// alone, from the median residual.
double significance_margin(double n, double median) {
  return 3.0 * std::sqrt(2.0 * n * (1.0 - 2.0 / CV_PI)) * median / 0.674;
}

// Shares of `r` that the ratio test and the significance test pass, on n-pixel sums (still:
// no shift, best: the best shift), above the contrast floor of 1 grey level.
std::pair<double, double> test_shares(const cv::Mat& still_sum, const cv::Mat& best, const cv::Rect& r, double n,
                                      double margin) {
  int ratio = 0, significant = 0;
  for (int y = r.y; y < r.y + r.height; ++y) {
    for (int x = r.x; x < r.x + r.width; ++x) {
      const float s0 = still_sum.at<float>(y, x), s1 = best.at<float>(y, x);
      if (s0 <= n) continue;
      ratio += s1 < 0.5f * s0 ? 1 : 0;
      significant += s0 - s1 > margin ? 1 : 0;
    }
  }
  return {ratio / static_cast<double>(r.area()), significant / static_cast<double>(r.area())};
}

// The median of `v` (reordered), at least 0.5 grey levels.
double median_residual(std::vector<std::uint8_t>& v) {
  auto mid = v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2);
  std::nth_element(v.begin(), mid, v.end());
  return std::max(0.5, static_cast<double>(*mid));
}

}  // namespace

// bear02's frame i at `size` (INTER_AREA, as a smaller input would be); empty when missing.
Frame bear_frame(const std::filesystem::path& dir, int i, cv::Size size) {
  Frame f;
  const cv::Mat img = cv::imread((dir / fmt::format("bear02_{:04d}.jpg", i)).string());
  if (img.empty()) return f;
  f.index = i;
  cv::resize(img, f.color, size, 0, 0, cv::INTER_AREA);
  cv::cvtColor(f.color, f.gray, cv::COLOR_BGR2GRAY);
  return f;
}

// `ev` of a tracker run over frames target-1 and target of bear02 at `size`; the body box.
struct BearPair {
  std::unique_ptr<Tracker> tracker;
  const MotionEvidence* ev = nullptr;
  cv::Rect body;
};

BearPair bear_pair(const std::filesystem::path& dir, const std::map<int, cv::Rect2d>& boxes, int target, cv::Size size) {
  TrackerConfig config;
  config.threads = 1;
  BearPair out;
  out.tracker = std::make_unique<Tracker>(config);
  for (int i = target - 1; i <= target; ++i) {
    const Frame f = bear_frame(dir, i, size);
    if (f.empty()) return out;
    out.ev = out.tracker->process(f).evidence;
  }
  out.body = body_box(boxes, target, size);
  return out;
}

// Calls report(target, size, pair) for the three annotated frames at both sizes; skips
// without the data.
void each_bear_pair(const std::function<void(int, cv::Size, const BearPair&)>& report) {
  const auto dir = test::shared_data_dir() / "fbms-bear02";
  if (!std::filesystem::exists(dir / "gt.txt")) GTEST_SKIP() << "needs ../shared/data/fbms-bear02";
  const auto boxes = read_boxes(dir / "gt.txt");
  for (const int target : {140, 160, 180}) {
    for (const cv::Size size : {cv::Size(640, 360), cv::Size(320, 180)}) {
      const BearPair pair = bear_pair(dir, boxes, target, size);
      ASSERT_NE(pair.ev, nullptr);
      report(target, size, pair);
    }
  }
}

TEST(EvidenceReport, DISABLED_BearBodyResidualAtTwoSizes) {
  each_bear_pair([](int target, cv::Size size, const BearPair& pair) {
    const MotionEvidence* ev = pair.ev;
    const cv::Rect body = pair.body;
    cv::Mat still, still5;
    cv::absdiff(ev->current, ev->warped_prev, still);
    cv::boxFilter(still, still5, CV_32F, {5, 5});
    const cv::Mat best = best_shift_residual(ev->current, ev->warped_prev, 4, 1.0, 5, true);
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
  });
}

TEST(EvidenceReport, DISABLED_BearBodyByPatchSizeAndShiftStep) {
  each_bear_pair([](int target, cv::Size size, const BearPair& pair) {
    const MotionEvidence& ev = *pair.ev;
    cv::Mat still;
    cv::absdiff(ev.current, ev.warped_prev, still);
    std::vector<std::uint8_t> residuals;
    for (int y = 0; y < size.height; y += 2) {
      for (int x = 0; x < size.width; x += 2) {
        if (ev.valid.at<std::uint8_t>(y, x) != 0) residuals.push_back(still.at<std::uint8_t>(y, x));
      }
    }
    ASSERT_FALSE(residuals.empty());
    const double median = median_residual(residuals);
    const cv::Rect ground = ground_strip(size);
    for (const double step : {1.0, 0.5}) {
      for (const int patch : {5, 9, 13}) {
        cv::Mat still_sum;
        cv::boxFilter(still, still_sum, CV_32F, {patch, patch}, {-1, -1}, false);
        const cv::Mat best = best_shift_residual(ev.current, ev.warped_prev, 4, step, patch, false);
        const double n = patch * patch;
        const double margin = significance_margin(n, median);
        const auto body = test_shares(still_sum, best, pair.body, n, margin);
        const auto floor = test_shares(still_sum, best, ground, n, margin);
        std::printf("frame %d at %dx%d (median residual %.0f), shift step %.1f, %dx%d patches: body ratio %.2f "
                    "significance %.2f | ground ratio %.2f significance %.2f\n",
                    target, size.width, size.height, median, step, patch, patch, body.first, body.second, floor.first,
                    floor.second);
      }
    }
  });
}

// Over k frames (frame t-k warped onto t through the tracker's composed homographies, grey
// images without the evidence's blur): the share of the body and of the ground that the ratio
// and significance tests pass with the best integer shift within 4k px, per k = 1..4.
TEST(EvidenceReport, DISABLED_BearBodyOverLongerBaselines) {
  const auto dir = test::shared_data_dir() / "fbms-bear02";
  if (!std::filesystem::exists(dir / "gt.txt")) GTEST_SKIP() << "needs ../shared/data/fbms-bear02";
  const auto boxes = read_boxes(dir / "gt.txt");
  constexpr int kMaxK = 4, kPatch = 5;
  for (const int target : {140, 160, 180}) {
    for (const cv::Size size : {cv::Size(640, 360), cv::Size(320, 180)}) {
      TrackerConfig config;
      config.threads = 1;
      Tracker tracker(config);
      std::vector<cv::Mat> grays;
      std::vector<cv::Matx33d> H_cur_prev;  // [i]: frame i-1 -> frame i
      for (int i = target - kMaxK; i <= target; ++i) {
        const Frame f = bear_frame(dir, i, size);
        ASSERT_FALSE(f.empty());
        H_cur_prev.push_back(tracker.process(f).ego.warp.H_cur_prev);
        grays.push_back(f.gray.clone());
      }
      const cv::Rect body = body_box(boxes, target, size), ground = ground_strip(size);
      const cv::Mat& cur = grays.back();
      const int last = kMaxK;
      for (int k = 1; k <= kMaxK; ++k) {
        cv::Matx33d H_cur_old = cv::Matx33d::eye();
        for (int j = last; j > last - k; --j) H_cur_old = H_cur_old * H_cur_prev[static_cast<std::size_t>(j)];
        cv::Mat warped, still, still_sum;
        cv::warpPerspective(grays[static_cast<std::size_t>(last - k)], warped, cv::Mat(H_cur_old), size, cv::INTER_LINEAR,
                            cv::BORDER_REPLICATE);
        cv::absdiff(cur, warped, still);
        std::vector<std::uint8_t> residuals(still.begin<std::uint8_t>(), still.end<std::uint8_t>());
        const double median = median_residual(residuals);
        cv::boxFilter(still, still_sum, CV_32F, {kPatch, kPatch}, {-1, -1}, false);
        const cv::Mat best = best_shift_residual(cur, warped, 4 * k, 1.0, kPatch, false);
        const double n = kPatch * kPatch;
        const double margin = significance_margin(n, median);
        const auto on_body = test_shares(still_sum, best, body, n, margin);
        const auto on_ground = test_shares(still_sum, best, ground, n, margin);
        std::printf("frame %d at %dx%d over %d frames (median residual %.0f): body ratio %.2f significance %.2f | ground "
                    "ratio %.2f significance %.2f\n",
                    target, size.width, size.height, k, median, on_body.first, on_body.second, on_ground.first,
                    on_ground.second);
      }
    }
  }
}
