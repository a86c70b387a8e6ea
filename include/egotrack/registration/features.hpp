#pragma once
/// @file features.hpp
/// Point correspondences between two frames: KLT tracking (goodFeaturesToTrack + pyramidal
/// Lucas-Kanade with a forward-backward check) or descriptor matching (ORB, SIFT).

#include <cstdint>
#include <span>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/features2d.hpp>

#include "egotrack/registration/config.hpp"
#include "egotrack/core/types.hpp"

namespace egotrack {

/// Matched points: prev[i] in the previous frame is cur[i] in the current one.
///
/// Invariant: prev, cur and distance have the same size. For descriptor matches the order
/// is by ascending descriptor distance (best first); for KLT it is detection order.
struct Correspondences {
  std::vector<cv::Point2f> prev, cur;
  std::vector<float> distance;  ///< Descriptor distance, lower = better; 0 for KLT.
  int features = 0;             ///< Features detected in prev.

  [[nodiscard]] std::size_t size() const { return prev.size(); }
  void clear() { prev.clear(), cur.clear(), distance.clear(), features = 0; }
};

/// Finds correspondences between consecutive frames, reusing its buffers and detectors.
///
/// When `prev` is the frame passed as `cur` in the previous call (same pixels buffer, index
/// and size), its pyramid (KLT) or keypoints and descriptors (ORB, SIFT) are taken from the
/// cache instead of being computed again; the result is the same either way.
/// Not thread-safe: one finder per stream.
class CorrespondenceFinder {
 public:
  /// Throws ConfigError for a bad config (validate(FeatureConfig)).
  explicit CorrespondenceFinder(const FeatureConfig& config);

  /// Correspondences from `prev` to `cur`. Precondition: both grey images non-empty and of
  /// the same size (otherwise the result is empty). A featureless frame gives an empty
  /// result, never an exception. The reference stays valid until the next call.
  const Correspondences& find(const Frame& prev, const Frame& cur);
  /// The same, with each KLT track started where `predicted` (a coarse warp prev -> cur, e.g.
  /// from Fourier-Mellin or the last pair's motion) maps its corner instead of where the corner
  /// was: LK then only corrects the prediction, so steps far beyond its pyramid's reach (tens of
  /// pixels, degrees of rotation) still track. Descriptor matching ignores the prediction.
  const Correspondences& find(const Frame& prev, const Frame& cur, const Warp& predicted);
  /// KLT only: tracks the corners of the last find() again, on the same two frames, from
  /// `predicted` (no new detection or pyramids). Precondition: the last find() was KLT and
  /// found corners; otherwise the result is empty.
  const Correspondences& track_again(const Warp& predicted);

  /// Regions of the previous frame (pixels) to take no features from, e.g. the boxes of
  /// objects known to move on their own; they apply to every later call until replaced (an
  /// empty span clears them). Regions covering more than `kMaxExcludedShare` of the frame
  /// are not applied (too little would be left to fit the camera's motion).
  void set_excluded_regions(std::span<const cv::Rect2d> regions_prev);
  static constexpr double kMaxExcludedShare = 0.6;

  [[nodiscard]] const FeatureConfig& config() const { return config_; }

 private:
  struct FrameKey {
    const std::uint8_t* data = nullptr;
    int index = -1;
    cv::Size size;
    std::uint64_t probe = 0;  // A few sampled pixels, against reuse of the same buffer.
    bool operator==(const FrameKey&) const = default;
  };
  static FrameKey key_of(const Frame& f);

  const Correspondences& find_impl(const Frame& prev, const Frame& cur, const Warp* predicted);
  void find_klt(const Frame& prev, const Frame& cur, const Warp* predicted);
  // LK from corners_ on pyr_prev_ to pyr_cur_ (started at `predicted`'s map when given), with
  // the forward-backward check, into result_.
  void track_klt(const Warp* predicted);
  // FeatureConfig::grid: corners_ from candidates_ (quality order), each cell's quota first.
  void spread_over_grid(cv::Size image);
  /// Whether the excluded regions apply to a frame of this size (not too much of it).
  [[nodiscard]] bool excluding(cv::Size frame) const;
  [[nodiscard]] bool excluded(cv::Point2f p_prev) const;
  void find_descriptors(const Frame& prev, const Frame& cur);
  void describe(const cv::Mat& gray, std::vector<cv::KeyPoint>& kps, cv::Mat& desc);

  FeatureConfig config_;
  Correspondences result_;
  std::vector<cv::Rect2d> excluded_;
  cv::Mat detect_mask_;  // goodFeaturesToTrack mask at the detection level, reused

  // KLT state: pyramids of the previous and the current frame (swapped after each call).
  std::vector<cv::Mat> pyr_prev_, pyr_cur_;
  FrameKey pyr_cur_key_;
  std::vector<cv::Point2f> corners_, tracked_, back_;
  std::vector<cv::Point2f> candidates_, leftover_;  // FeatureConfig::grid selection
  std::vector<int> cell_count_;
  std::vector<std::uint8_t> status_fw_, status_bw_;
  std::vector<float> err_;

  // Descriptor state.
  cv::Ptr<cv::Feature2D> detector_;
  cv::Ptr<cv::DescriptorMatcher> matcher_;
  std::vector<cv::KeyPoint> kp_prev_, kp_cur_;
  cv::Mat desc_prev_, desc_cur_;
  FrameKey desc_cur_key_;
  std::vector<cv::DMatch> matches_;
  std::vector<std::vector<cv::DMatch>> knn_;
};

}  // namespace egotrack
