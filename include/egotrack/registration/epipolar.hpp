#pragma once
/// @file epipolar.hpp
/// Jung et al.'s epipolar background split (Jung, Cho, Kim & Chang 2020): split matched features
/// into background and foreground by their distance to the epipolar line, with the fundamental
/// matrix started from the IMU (F = K^-T [t]x R K^-1) or, without an IMU, from RANSAC (the paper's
/// "previous method"), refined by normalised eight-point refits on the background, RANSAC removing
/// what remains; then the registration warp is fitted on background features only.
///
/// The split is reported in EgoMotion::points_prev / EgoMotion::foreground (1 = moving).

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "egotrack/registration/config.hpp"
#include "egotrack/registration/estimator.hpp"
#include "egotrack/core/camera.hpp"
#include "egotrack/core/types.hpp"

namespace egotrack {

/// The outcome of split_by_epipolar / split_by_displacement.
///
/// Invariant: when ok, foreground and distance have one entry per correspondence and
/// background_count == number of zeros in foreground.
struct EpipolarSplit {
  bool ok = false;
  std::string message;                 ///< Why not ok.
  std::vector<std::uint8_t> foreground;  ///< 1 = moving (far from its epipolar line / moved).
  std::vector<float> distance;         ///< Epipolar distance (or displacement), pixels, of the final F.
  cv::Matx33d F_cur_prev = cv::Matx33d::zeros();  ///< Final F: x_cur^T F x_prev = 0 (unit norm).
  int background_count = 0;
  int iterations = 0;                  ///< Eight-point refits done.
  bool used_prior = false;             ///< Started from the given F (IMU) rather than RANSAC.
  bool static_camera = false;          ///< Split by displacement (static-camera branch).
  bool pure_rotation = false;          ///< Split by the rotation-only homography (split_by_rotation).
};

/// Distance of `cur` from the epipolar line F * prev in the current image (Jung et al. Eq. 7).
[[nodiscard]] double epipolar_distance(const cv::Matx33d& F_cur_prev, cv::Point2f prev, cv::Point2f cur);

/// Samples a RANSAC-style search draws so that, with probability `confidence`, one of them
/// holds `sample_size` inliers when `outlier_share` of the points are outliers:
/// ceil(log(1 - confidence) / log(1 - (1 - outlier_share)^sample_size)), at least 1.
[[nodiscard]] int samples_needed(double confidence, double outlier_share, int sample_size);

/// The epipolar split of given correspondences (prev[i] <-> cur[i]). With `F_prior`
/// (normally fundamental_from_motion of the IMU), the first split uses it at
/// config.prior_threshold; without, F comes from RANSAC on all correspondences
/// (config.ransac_threshold). Then `config.iterations` rounds of: F = normalised eight-point
/// fit on the background, split again (with the prior, the threshold steps down to
/// config.threshold); then RANSAC on the background (config.ransac_threshold), an eight-point
/// fit on its inliers, and the final split of every correspondence at config.threshold.
/// ok = false (with a message) when fewer than `config.min_background` background features
/// remain or F cannot be fitted. Precondition: prev.size() == cur.size().
[[nodiscard]] EpipolarSplit split_by_epipolar(const std::vector<cv::Point2f>& prev,
                                              const std::vector<cv::Point2f>& cur,
                                              const std::optional<cv::Matx33d>& F_prior,
                                              const EpipolarConfig& config);

/// The static-camera branch: foreground = displacement > config.static_displacement.
[[nodiscard]] EpipolarSplit split_by_displacement(const std::vector<cv::Point2f>& prev,
                                                  const std::vector<cv::Point2f>& cur,
                                                  const EpipolarConfig& config);

/// The rotating-camera branch (the IMU rotates but does not translate): a static point moves
/// by H = K R K^-1 whatever its depth; foreground = transfer error > config.static_displacement.
[[nodiscard]] EpipolarSplit split_by_rotation(const std::vector<cv::Point2f>& prev,
                                              const std::vector<cv::Point2f>& cur, const cv::Matx33d& H_cur_prev,
                                              const EpipolarConfig& config);

/// Harris corners (sub-pixel) with SIFT or ORB descriptors, matched between two grey images
/// with the ratio test and a mutual-nearest check.
struct FeatureMatches {
  std::vector<cv::Point2f> prev, cur;
  int features_prev = 0, features_cur = 0;
};

/// The epipolar estimator (`--estimator epipolar`).
///
/// K is needed with an IMU log (it turns R, t into F) and must be the intrinsics of the frames
/// as given (after any resize). With K but without IMU samples for a pair, F starts from the
/// essential matrix (five-point RANSAC); with neither, from RANSAC on F (weaker: eight
/// unknowns, no positive-depth constraint). EgoMotion::epipolar carries the pair's geometry. The warp model is config.model (any WarpModelKind), fitted by least squares
/// (fit_warp) on the background features, or on the inliers of a RANSAC homography among them
/// with epipolar.robust_warp.
class EpipolarEstimator final : public EgoMotionEstimator {
 public:
  /// Throws ConfigError for a bad config, or when `imu` is non-empty but `K` is absent.
  EpipolarEstimator(const EstimatorConfig& config, std::optional<cv::Matx33d> K, std::vector<ImuSample> imu);
  ~EpipolarEstimator() override;

  [[nodiscard]] EgoMotion estimate(const Frame& prev, const Frame& cur) override;
  /// A live IMU's motion for the next estimate(), in place of the log's (needs K). Without its
  /// translation (a gyroscope only), the translation's direction is fitted to the matches under
  /// the IMU's rotation (translation_given_rotation), and the static-camera branch is not taken.
  void set_motion_prior(const std::optional<MotionPrior>& prior) override { prior_ = prior; }
  [[nodiscard]] std::string_view name() const override { return "epipolar"; }

  /// The split of the last estimate() (F, distances, branch taken).
  [[nodiscard]] const EpipolarSplit& last_split() const { return split_; }
  /// The matches of the last estimate().
  [[nodiscard]] const FeatureMatches& last_matches() const { return matches_; }

 private:
  struct Impl;
  EstimatorConfig config_;
  std::optional<cv::Matx33d> K_;
  std::vector<ImuSample> imu_;
  std::optional<MotionPrior> prior_;  // for the next estimate() only
  std::unique_ptr<Impl> impl_;
  EpipolarSplit split_;
  FeatureMatches matches_;
};

/// The factory make_estimator uses for EstimatorKind::Epipolar (no IMU, no K: RANSAC F).
[[nodiscard]] std::unique_ptr<EgoMotionEstimator> make_epipolar_estimator(
    const EstimatorConfig& config, std::optional<cv::Matx33d> K = std::nullopt, std::vector<ImuSample> imu = {});

}  // namespace egotrack
