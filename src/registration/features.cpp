#include "egotrack/registration/features.hpp"

#include <algorithm>
#include <numeric>

#include <opencv2/imgproc.hpp>
#include <opencv2/video/tracking.hpp>

namespace egotrack {

CorrespondenceFinder::CorrespondenceFinder(const FeatureConfig& config) : config_(config) {
  validate(config_);
  switch (config_.kind) {
    case FeatureKind::Klt: break;
    case FeatureKind::Orb:
      detector_ = cv::ORB::create(config_.max_features);
      matcher_ = cv::BFMatcher::create(cv::NORM_HAMMING, /*crossCheck=*/true);
      break;
    case FeatureKind::Sift:
      detector_ = cv::SIFT::create(config_.max_features);
      matcher_ = cv::BFMatcher::create(cv::NORM_L2, /*crossCheck=*/false);
      break;
  }
}

CorrespondenceFinder::FrameKey CorrespondenceFinder::key_of(const Frame& f) {
  FrameKey k;
  k.data = f.gray.data;
  k.index = f.index;
  k.size = f.gray.size();
  if (f.gray.empty()) return k;
  // FNV-1a over a sparse 8x8 sample: cheap, and catches a buffer refilled in place.
  std::uint64_t h = 1469598103934665603ull;
  for (int j = 0; j < 8; ++j) {
    const auto* row = f.gray.ptr<std::uint8_t>(j * (f.gray.rows - 1) / 7);
    for (int i = 0; i < 8; ++i) {
      h ^= row[i * (f.gray.cols - 1) / 7];
      h *= 1099511628211ull;
    }
  }
  k.probe = h;
  return k;
}

const Correspondences& CorrespondenceFinder::find(const Frame& prev, const Frame& cur) {
  return find_impl(prev, cur, nullptr);
}

const Correspondences& CorrespondenceFinder::find(const Frame& prev, const Frame& cur, const Warp& predicted) {
  return find_impl(prev, cur, &predicted);
}

const Correspondences& CorrespondenceFinder::track_again(const Warp& predicted) {
  const int features = result_.features;
  result_.clear();
  if (config_.kind != FeatureKind::Klt || corners_.empty() || pyr_prev_.empty() || pyr_cur_.empty()) return result_;
  result_.features = features;
  track_klt(&predicted);
  return result_;
}

const Correspondences& CorrespondenceFinder::find_impl(const Frame& prev, const Frame& cur, const Warp* predicted) {
  result_.clear();
  if (prev.gray.empty() || cur.gray.empty() || prev.gray.size() != cur.gray.size() ||
      prev.gray.type() != CV_8UC1 || cur.gray.type() != CV_8UC1) {
    return result_;
  }
  if (config_.kind == FeatureKind::Klt) {
    find_klt(prev, cur, predicted);
  } else {
    find_descriptors(prev, cur);
  }
  return result_;
}

void CorrespondenceFinder::set_excluded_regions(std::span<const cv::Rect2d> regions_prev) {
  excluded_.assign(regions_prev.begin(), regions_prev.end());
}

bool CorrespondenceFinder::excluding(cv::Size frame) const {
  if (excluded_.empty()) return false;
  double area = 0.0;  // overlaps counted twice: errs towards not excluding
  const cv::Rect2d whole(0, 0, frame.width, frame.height);
  for (const auto& r : excluded_) area += (r & whole).area();
  return area <= kMaxExcludedShare * whole.area();
}

bool CorrespondenceFinder::excluded(cv::Point2f p) const {
  for (const auto& r : excluded_) {
    if (p.x >= r.x && p.y >= r.y && p.x < r.x + r.width && p.y < r.y + r.height) return true;
  }
  return false;
}

void CorrespondenceFinder::spread_over_grid(cv::Size image) {
  // candidates_ are in quality order: each cell's quota first, then the strongest rest.
  const int g = config_.grid;
  const int quota = std::max(1, config_.max_features / (g * g));
  cell_count_.assign(static_cast<std::size_t>(g * g), 0);
  corners_.clear();
  leftover_.clear();
  const double cw = static_cast<double>(image.width) / g, ch = static_cast<double>(image.height) / g;
  for (const auto& p : candidates_) {
    const int cx = std::min(g - 1, static_cast<int>(p.x / cw)), cy = std::min(g - 1, static_cast<int>(p.y / ch));
    int& n = cell_count_[static_cast<std::size_t>(cy * g + cx)];
    if (n < quota && static_cast<int>(corners_.size()) < config_.max_features) {
      ++n;
      corners_.push_back(p);
    } else {
      leftover_.push_back(p);
    }
  }
  for (const auto& p : leftover_) {
    if (static_cast<int>(corners_.size()) >= config_.max_features) break;
    corners_.push_back(p);
  }
}

void CorrespondenceFinder::find_klt(const Frame& prev, const Frame& cur, const Warp* predicted) {
  const cv::Size win(config_.klt_window, config_.klt_window);
  const FrameKey kp = key_of(prev);
  if (kp == pyr_cur_key_ && !pyr_cur_.empty()) {
    std::swap(pyr_prev_, pyr_cur_);
  } else {
    cv::buildOpticalFlowPyramid(prev.gray, pyr_prev_, win, config_.klt_levels);
  }
  cv::buildOpticalFlowPyramid(cur.gray, pyr_cur_, win, config_.klt_levels);
  pyr_cur_key_ = key_of(cur);

  // Corners on a coarser level cost a fraction (the eigenvalue image is the cost); LK only
  // needs texture in its window, so a corner found at half resolution tracks as well.
  // buildOpticalFlowPyramid stops early on small images: detect on the coarsest it built.
  const int L = std::max(0, std::min(config_.detect_level, static_cast<int>(pyr_prev_.size()) / 2 - 1));
  const double scale = static_cast<double>(1 << L);
  // With derivatives, the pyramid interleaves image and derivative: level L is entry 2L.
  const cv::Mat& detect_on = L == 0 ? prev.gray : pyr_prev_[static_cast<std::size_t>(2 * L)];
  // Excluded regions are masked out of the detection, so all max_features corners fall on
  // the rest of the frame.
  const bool masking = excluding(prev.gray.size());
  if (masking) {
    detect_mask_.create(detect_on.size(), CV_8UC1);
    detect_mask_.setTo(255);
    for (const auto& r : excluded_) {
      const cv::Rect at_level(cv::Point(static_cast<int>(std::floor(r.x / scale)), static_cast<int>(std::floor(r.y / scale))),
                              cv::Point(static_cast<int>(std::ceil((r.x + r.width) / scale)),
                                        static_cast<int>(std::ceil((r.y + r.height) / scale))));
      detect_mask_(at_level & cv::Rect(0, 0, detect_mask_.cols, detect_mask_.rows)).setTo(0);
    }
  }
  if (config_.grid > 1) {
    cv::goodFeaturesToTrack(detect_on, candidates_, 4 * config_.max_features, config_.quality_level,
                            config_.min_distance / scale, masking ? detect_mask_ : cv::noArray());
    spread_over_grid(detect_on.size());
  } else {
    cv::goodFeaturesToTrack(detect_on, corners_, config_.max_features, config_.quality_level,
                            config_.min_distance / scale, masking ? detect_mask_ : cv::noArray());
  }
  if (L > 0) {
    // Level-L pixel centres map to (x + 0.5) 2^L - 0.5 at full resolution.
    for (auto& p : corners_) p = (p + cv::Point2f(0.5f, 0.5f)) * static_cast<float>(scale) - cv::Point2f(0.5f, 0.5f);
  }
  result_.features = static_cast<int>(corners_.size());
  if (corners_.empty()) return;
  track_klt(predicted);
}

void CorrespondenceFinder::track_klt(const Warp* predicted) {
  const cv::Size win(config_.klt_window, config_.klt_window);
  const cv::TermCriteria crit(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, config_.klt_iterations, 0.01);
  int flags = 0;
  if (predicted) {
    tracked_.resize(corners_.size());
    for (std::size_t i = 0; i < corners_.size(); ++i) tracked_[i] = cv::Point2f(predicted->map(corners_[i]));
    flags = cv::OPTFLOW_USE_INITIAL_FLOW;
  }
  cv::calcOpticalFlowPyrLK(pyr_prev_, pyr_cur_, corners_, tracked_, status_fw_, err_, win, config_.klt_levels, crit,
                           flags);
  // Forward-backward check (Kalal et al.): track back from cur and keep the points that
  // return where they started. DESIGN.md: without it two-pass errs 3.8 px on real data.
  back_ = corners_;  // initial guess for the backward pass
  cv::calcOpticalFlowPyrLK(pyr_cur_, pyr_prev_, tracked_, back_, status_bw_, err_, win, config_.klt_levels, crit,
                           cv::OPTFLOW_USE_INITIAL_FLOW);
  const float w = static_cast<float>(pyr_cur_[0].cols - 1), h = static_cast<float>(pyr_cur_[0].rows - 1);
  const double max_fb2 = config_.max_fb_error * config_.max_fb_error;
  result_.prev.reserve(corners_.size());
  result_.cur.reserve(corners_.size());
  result_.distance.reserve(corners_.size());
  for (std::size_t i = 0; i < corners_.size(); ++i) {
    if (!status_fw_[i] || !status_bw_[i]) continue;
    const cv::Point2f& q = tracked_[i];
    if (!(q.x >= 0 && q.y >= 0 && q.x <= w && q.y <= h)) continue;
    const cv::Point2f d = back_[i] - corners_[i];
    if (d.x * d.x + d.y * d.y > max_fb2) continue;
    result_.prev.push_back(corners_[i]);
    result_.cur.push_back(q);
    result_.distance.push_back(0.0f);
  }
}

void CorrespondenceFinder::describe(const cv::Mat& gray, std::vector<cv::KeyPoint>& kps, cv::Mat& desc) {
  kps.clear();
  detector_->detectAndCompute(gray, cv::noArray(), kps, desc);
  if (kps.empty()) desc.release();
}

void CorrespondenceFinder::find_descriptors(const Frame& prev, const Frame& cur) {
  const FrameKey kp = key_of(prev);
  if (kp == desc_cur_key_) {
    std::swap(kp_prev_, kp_cur_);
    std::swap(desc_prev_, desc_cur_);
  } else {
    describe(prev.gray, kp_prev_, desc_prev_);
  }
  describe(cur.gray, kp_cur_, desc_cur_);
  desc_cur_key_ = key_of(cur);
  result_.features = static_cast<int>(kp_prev_.size());
  if (desc_prev_.empty() || desc_cur_.empty()) return;

  matches_.clear();
  if (config_.kind == FeatureKind::Orb) {
    matcher_->match(desc_prev_, desc_cur_, matches_);  // cross-checked
  } else {
    knn_.clear();
    matcher_->knnMatch(desc_prev_, desc_cur_, knn_, 2);
    for (const auto& k : knn_) {
      if (k.size() == 2 && k[0].distance < config_.ratio * k[1].distance) matches_.push_back(k[0]);
      if (k.size() == 1) matches_.push_back(k[0]);
    }
  }
  // Best first; ties by query index so the order does not depend on the sort.
  std::sort(matches_.begin(), matches_.end(), [](const cv::DMatch& a, const cv::DMatch& b) {
    return a.distance != b.distance ? a.distance < b.distance : a.queryIdx < b.queryIdx;
  });
  result_.prev.reserve(matches_.size());
  result_.cur.reserve(matches_.size());
  result_.distance.reserve(matches_.size());
  const bool masking = excluding(prev.gray.size());
  for (const auto& m : matches_) {
    if (masking && excluded(kp_prev_[static_cast<std::size_t>(m.queryIdx)].pt)) continue;
    result_.prev.push_back(kp_prev_[static_cast<std::size_t>(m.queryIdx)].pt);
    result_.cur.push_back(kp_cur_[static_cast<std::size_t>(m.trainIdx)].pt);
    result_.distance.push_back(m.distance);
  }
}

}  // namespace egotrack
