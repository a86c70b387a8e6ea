#pragma once
/// @file types.hpp
/// The value types through which the stages meet: Frame, Warp, EgoMotion, MotionEvidence,
/// Particle, Cluster and Track. Stages never see each other's internals, only these.
///
/// Conventions, everywhere in egotrack:
/// - pixel coordinates are (x, y) with x to the right and y down, the centre of the top-left
///   pixel at (0, 0);
/// - frame numbers (`Frame::index`) are 1-based positions in the input *before* any stride;
/// - a transform is named after the frames it maps between, destination first:
///   `H_cur_prev` maps a pixel of the previous processed frame to its place in the current one;
/// - boxes are `cv::Rect2d` (left, top, width, height) in pixels.

#include <array>
#include <cstdint>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include <opencv2/core.hpp>

#include "egotrack/core/enum_names.hpp"

namespace egotrack {

/// One image of a sequence.
struct Frame {
  int index = 0;           ///< 1-based position in the input before the stride.
  double timestamp = 0.0;  ///< Seconds; index / fps when the source does not say.
  cv::Mat color;           ///< CV_8UC3, BGR.
  cv::Mat gray;            ///< CV_8UC1, same size as color.
  std::string source;      ///< File the frame came from (image path, or video path).

  [[nodiscard]] cv::Size size() const { return gray.size(); }
  [[nodiscard]] bool empty() const { return gray.empty(); }
};

/// The 2-D warp models. Affine, bilinear and pseudo-perspective are Jung & Sukhatme's
/// (ego-motion report Eq. 1-3).
enum class WarpModelKind : std::uint8_t {
  Similarity,         ///< 4 parameters: x' = a x - b y + tx, y' = b x + a y + ty.
  Affine,             ///< 6 parameters (Eq. 1).
  Bilinear,           ///< 8 parameters (Eq. 2).
  PseudoPerspective,  ///< 10 parameters (Eq. 3).
  Homography,         ///< 8 parameters: h11..h32 with h33 = 1.
};

template <>
struct EnumNames<WarpModelKind> {
  static constexpr std::string_view what = "warp model";
  static constexpr std::array<std::pair<WarpModelKind, std::string_view>, 5> names{
      {{WarpModelKind::Affine, "affine"},
       {WarpModelKind::Bilinear, "bilinear"},
       {WarpModelKind::PseudoPerspective, "pseudo-perspective"},
       {WarpModelKind::Homography, "homography"},
       {WarpModelKind::Similarity, "similarity"}}};
};

/// Number of parameters of a model.
[[nodiscard]] int num_params(WarpModelKind model);

/// A warp that maps a pixel of the previous frame to its place in the current frame.
///
/// `params` holds the model's own parameters in pixel coordinates, in the order of the ego-motion
/// report's Eq. 1-3 (a0, a1, ...); for a homography h11, h12, h13, h21, h22, h23, h31, h32; for a
/// similarity a, b, tx, ty. Unused trailing entries are 0. `H_cur_prev` is exact for similarity,
/// affine and homography; for bilinear and pseudo-perspective it is the least-squares homography
/// closest to the warp over the frame it was fitted on (what the ego CSV writes in h11..h33).
struct Warp {
  WarpModelKind model = WarpModelKind::Affine;
  std::array<double, 10> params{1, 0, 0, 0, 1, 0, 0, 0, 0, 0};
  cv::Matx33d H_cur_prev = cv::Matx33d::eye();

  /// The identity warp of the given model.
  [[nodiscard]] static Warp identity(WarpModelKind model = WarpModelKind::Affine);
  /// Maps a point of the previous frame to the current frame with the full model.
  [[nodiscard]] cv::Point2d map(cv::Point2d p_prev) const;
};

/// The two-view geometry of a frame pair, as an estimator that fits one found it (the epipolar
/// estimator). A parallax-aware evidence model needs it beyond the 2-D warp: a static point's
/// match lies on its epipolar line whatever its depth, and with K and the camera's rotation
/// and translation its place along the line follows from its depth.
struct EpipolarGeometry {
  bool ok = false;                        ///< F (and, when calibrated, R and t) are valid.
  cv::Matx33d F_cur_prev = cv::Matx33d::zeros();  ///< x_cur^T F x_prev = 0, pixels, unit norm.
  bool calibrated = false;                ///< K known: R, t (and E = [t]x R) valid.
  cv::Matx33d K = cv::Matx33d::eye();     ///< Intrinsics of both frames.
  cv::Matx33d R_cur_prev = cv::Matx33d::eye();  ///< X_cur = R X_prev + t (camera coordinates).
  cv::Vec3d t_cur_prev{0, 0, 0};          ///< Metres when `metric` (the IMU's), else unit length.
  bool metric = false;                    ///< t is in metres (an IMU gave its length).
  /// The translation is too small for epipolar geometry (a rotating or still camera): only
  /// the rotation-only homography K R K^-1 (or the 2-D warp without K) describes the pair.
  bool pure_rotation = false;
  /// Median residual of the background matches after the best homography, pixels: the
  /// parallax a 2-D warp leaves (how much depth the scene shows).
  double homography_residual = 0.0;
  std::string source;  ///< "imu", "essential", "fundamental", "rotation" or "still".
  /// The matches the fit used, in cur, aligned with EgoMotion::points_prev / foreground.
  std::vector<cv::Point2f> points_cur;
};

/// The camera's motion between two frames, as one estimator saw it.
///
/// Invariant: when `ok` is false, `warp` is the identity and must not be trusted; `message`
/// says why (e.g. "12 features, need 20").
struct EgoMotion {
  Warp warp;                  ///< Maps a pixel of prev to its place in cur.
  bool ok = false;            ///< Whether an estimate could be made and is trustworthy.
  int features = 0;           ///< Features detected in prev.
  int matches = 0;            ///< Correspondences the fit started from (N).
  int inliers = 0;            ///< Correspondences the final fit used (M).
  double rms = 0.0;           ///< Residual RMS over the inliers, pixels.
  double confidence = 0.0;    ///< In [0, 1]; estimator-specific (inlier share, peak strength).
  std::string estimator;      ///< Which estimator made it ("two-pass", ...).
  std::string message;        ///< Why it is not ok, or empty.
  /// Optional per-correspondence diagnostics (the epipolar split): points in prev and
  /// whether each was classified as foreground (moving). Empty for most estimators.
  std::vector<cv::Point2f> points_prev;
  std::vector<std::uint8_t> foreground;
  /// The pair's epipolar geometry, when the estimator fits one (ok = false otherwise).
  EpipolarGeometry epipolar;
};

/// The motion evidence of one frame: the ego-motion-compensated difference image.
///
/// Invariants: `diff` is CV_32F in [0, 1] and 0 outside the valid region; `valid` is CV_8U
/// (255 inside R); `integral` is the CV_64F integral image of `diff`, one row and column
/// larger, so any window mean is O(1).
struct MotionEvidence {
  int frame = 0;            ///< Frame::index of the current frame.
  bool trusted = false;     ///< False when the ego-motion was not ok: do not weight by it.
  cv::Mat diff;             ///< I_d, CV_32F in [0, 1], 0 outside R.
  cv::Mat valid;            ///< R, CV_8U, 255 where the source pixel lies inside prev.
  cv::Mat integral;         ///< Integral image of diff, CV_64F, (rows+1) x (cols+1).
  cv::Mat raw_diff;         ///< |cur - prev| without compensation, CV_32F in [0, 1].
  cv::Mat warped_prev;      ///< prev warped onto cur, CV_8U.
  /// cur as it was compared with warped_prev (same smoothing), CV_8U; empty when the model
  /// keeps none. With warped_prev it lets a later stage test which motion explains a pixel.
  cv::Mat current;
  /// Disparity of the current frame (stereo evidence), CV_32F pixels, <= 0 where none was
  /// measured; empty when the evidence knows no depth (mono). Lets the clusterer keep objects
  /// at different depths apart where their images touch.
  cv::Mat disparity;
  /// The evidence model that made it (EvidenceModel::name()), with how it made it when it has
  /// several ways (the epipolar evidence's fallbacks, auto's choice).
  std::string model = "difference";

  [[nodiscard]] cv::Size size() const { return diff.size(); }
  /// Mean of `diff` over the window [x0, x1) x [y0, y1), clipped to the image; 0 when the
  /// clipped window is empty.
  [[nodiscard]] double window_mean(int x0, int y0, int x1, int y1) const;
};

/// One particle of the default model, as the filter hands it out.
struct Particle {
  float x = 0, y = 0;    ///< Position in the current frame, pixels.
  float vx = 0, vy = 0;  ///< Own velocity (ego-motion removed), pixels per frame.
  float weight = 0;      ///< Normalised importance weight (sums to 1 over the set).
};

/// A group of particles that gathers on one thing, with amcl-style statistics.
struct Cluster {
  int num_particles = 0;
  double mass = 0.0;           ///< Sum of the particles' weights.
  cv::Point2d mean;            ///< Weighted mean position.
  cv::Matx22d covariance;      ///< Weighted position covariance.
  cv::Point2d velocity;        ///< Weighted mean own velocity, pixels per frame.
  cv::Rect2d box;              ///< Extent of the object (see docs/tracking.md), pixels.
  double evidence = 0.0;       ///< Mean of I_d inside box.
  /// Its own displacement since the previous processed frame (ego-motion removed), pixels,
  /// measured on its pixels (ClusterConfig::motion_region); false when none was measured.
  bool shift_measured = false;
  cv::Point2d shift;
};

enum class TrackState : std::uint8_t { Tentative, Confirmed, Ended };

/// A tracked object with a stable id.
struct Track {
  int id = 0;
  TrackState state = TrackState::Tentative;
  cv::Rect2d box;            ///< Smoothed box, pixels.
  cv::Point2d centre;        ///< Box centre.
  cv::Point2d velocity;      ///< Pixels per frame.
  double confidence = 0.0;   ///< In [0, 1].
  int age = 0;               ///< Frames since birth.
  int hits = 0;              ///< Frames with an associated cluster.
  int misses = 0;            ///< Consecutive frames without one.
  std::vector<cv::Point2d> trail;  ///< Recent centres, oldest first.
};

/// One box of one frame, as MOTChallenge files hold them (ground truth, detections, tracks).
struct BoxRecord {
  int frame = 0;            ///< 1-based frame number.
  int id = -1;              ///< Track or object id; -1 for untracked detections.
  cv::Rect2d box;           ///< left, top, width, height in pixels.
  double confidence = 1.0;  ///< Column 7 (for ground truth: 1 = considered, 0 = ignore).
  int object_class = 1;     ///< Column 8 of ground truth (1 = pedestrian); -1 for results.
};

}  // namespace egotrack
