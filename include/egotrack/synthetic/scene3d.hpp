#pragma once
/// @file scene3d.hpp
/// Synthetic 3-D scenes with exact ground truth: a pinhole camera with known K moving through
/// a piecewise-planar textured world (ground plane, facades at several depths, an enclosing
/// box), with textured planar moving objects at their own depths and 3-D motions, rendered by
/// a per-pixel depth test (each plane is one cv::warpPerspective of its texture).
///
/// World frame: x right, y down, z forward at frame 1 (the camera convention), metres; the
/// ground is the plane y = +camera_height. Camera frames: x right, y down, z along the optical
/// axis. Poses are R_world_cam and the camera centre in world coordinates.

#include <filesystem>
#include <optional>
#include <vector>

#include <opencv2/core.hpp>

#include "egotrack/core/camera.hpp"
#include "egotrack/core/enum_names.hpp"
#include "egotrack/core/types.hpp"

namespace egotrack {

/// How the camera moves.
enum class CameraPath : std::uint8_t {
  Forward,  ///< Straight ahead with a sinusoidal yaw (a car on a road, a walking robot).
  Turning,  ///< Ahead along a curve with a constant yaw rate.
  Lateral,  ///< Sideways (along x), looking ahead: the epipoles lie at infinity.
};
template <>
struct EnumNames<CameraPath> {
  static constexpr std::string_view what = "camera path";
  static constexpr std::array<std::pair<CameraPath, std::string_view>, 3> names{
      {{CameraPath::Forward, "forward"}, {CameraPath::Turning, "turning"}, {CameraPath::Lateral, "lateral"}}};
};

/// What the static world is made of.
enum class SceneLayout : std::uint8_t {
  Blocks,  ///< Facades at 6-12 m to each side and frontal buildings at 30-85 m; objects
           ///< anchored to the camera (a fifth of the image, docs/epipolar.md).
  Street,  ///< A street along the camera's path (curved for the turning path; seen from the
           ///< side for the lateral one): facades with setbacks and gaps onto a second row,
           ///< raised sidewalks, parked vehicles along the kerbs, and pedestrian-sized walkers
           ///< on the ground walking along it or across it (docs/parallax.md).
};
template <>
struct EnumNames<SceneLayout> {
  static constexpr std::string_view what = "scene layout";
  static constexpr std::array<std::pair<SceneLayout, std::string_view>, 2> names{
      {{SceneLayout::Blocks, "blocks"}, {SceneLayout::Street, "street"}}};
};

/// Everything that shapes a 3-D scene. validate(const Scene3dConfig&) throws ConfigError
/// naming the key (scene3d.<field>).
struct Scene3dConfig {
  int frames = 40;
  cv::Size size{640, 480};
  double fov_deg = 65.0;          ///< Horizontal field of view; fx = fy = (w/2) / tan(fov/2).
  CameraPath path = CameraPath::Forward;
  SceneLayout layout = SceneLayout::Blocks;
  double speed = 0.4;             ///< Camera speed, metres per frame (lateral: sideways).
  double yaw_amplitude_deg = 3.0; ///< Forward: amplitude of the sinusoidal yaw.
  double yaw_rate_deg = 1.0;      ///< Turning: yaw per frame.
  double camera_height = 1.5;     ///< Metres above the ground.
  int objects = 3;                ///< Moving objects (0 = a static world).
  /// Target share of the image the objects cover (sum of their projected areas at frame 1);
  /// the achieved per-frame share is in Scene3dSequence::coverage.
  double object_coverage = 0.2;
  /// Own motion of the objects relative to the camera: along each axis of the camera frame
  /// (x, y, z) an object moves at a constant speed (drawn from [0.6, 1.4] x object_speed,
  /// random sign; metres per frame) and bounces back at +-object_range (metres) around its
  /// start, like a walker or a car crossing to and fro; plus a slow yaw of up to 10 degrees.
  /// The values are for an object at 10 m and scale with its depth (so the image motion and
  /// the relative change of size are about the same for near and far objects).
  cv::Vec3d object_speed{0.25, 0.2, 0.1};
  cv::Vec3d object_range{1.5, 0.8, 1.5};
  /// Street layout: `objects` is the number of walkers, and these shape the street.
  double street_half_width = 5.0;  ///< Facades this far from the centre line (plus a 0-1.5 m setback), metres.
  double parked_share = 0.5;       ///< Share of each kerb taken by parked vehicles, in [0, 1].
  double along_share = 0.5;        ///< Share of the walkers walking along the street (the rest cross it).
  /// Depth of the walkers from the camera at the middle frame, metres. At the horizontal field
  /// of view of 65 deg a 0.42-0.6 m wide walker is then 4-35 px wide at 320x240 (twice that at
  /// 640x480): the size is set in metres, so both resolutions see the same street.
  cv::Vec2d walker_depth{5.0, 24.0};
  cv::Vec2d walker_speed{0.9, 1.6};  ///< Range of the walkers' speeds, metres per second (fps converts).
  unsigned seed = 1;
  /// Texture contrast of the distant walls (110 m) and the sky, relative to the near surfaces'
  /// 0.9: aerial haze. High values put strong texture behind every facade edge, and the
  /// T-junctions there make corners that move with neither surface.
  double far_contrast = 0.3;
  double noise_sigma = 1.0;       ///< Std of the Gaussian sensor noise, grey levels (>= 0).
  /// Render at this many times the resolution and average down (anti-aliasing), in [1, 4].
  int supersample = 2;
  double fps = 10.0;              ///< Frame::timestamp = index / fps.
  /// IMU error model (Jung et al.'s epipolar split uses a calibrated IMU): per-frame Gaussian noise
  /// and a constant bias, on the rotation (degrees, per axis of the rotation vector) and the
  /// translation (metres, per axis) of each ImuSample. The true motion is in
  /// Scene3dSequence::imu_true.
  double imu_rotation_noise_deg = 0.0;
  double imu_translation_noise = 0.0;
  cv::Vec3d imu_rotation_bias_deg{0, 0, 0};
  cv::Vec3d imu_translation_bias{0, 0, 0};
  /// Keep each frame's depth map (Scene3dSequence::depth), for exact background motion.
  bool keep_depth = true;
  /// Also render a right camera `stereo_baseline` metres to the right (Scene3dSequence::right).
  bool stereo = false;
  double stereo_baseline = 0.12;
};
void validate(const Scene3dConfig& c);

/// A rendered 3-D sequence and its ground truth. All vectors are indexed by frame - 1.
struct Scene3dSequence {
  std::vector<Frame> frames;            ///< Frame::index 1..N.
  std::vector<cv::Mat> masks;           ///< CV_8U, 255 on moving objects.
  std::vector<cv::Mat> labels;          ///< CV_8U, object id (1..objects) or 0 for background.
  std::vector<cv::Mat> depth;           ///< CV_32F z-depth, metres (when keep_depth).
  std::vector<BoxRecord> ground_truth;  ///< Visible box of each object per frame (MOT gt).
  std::vector<double> coverage;         ///< Share of the image covered by objects, per frame.
  cv::Matx33d K = cv::Matx33d::eye();
  std::vector<CameraPose> poses;        ///< The (left) camera.
  std::vector<ImuSample> imu;           ///< Frames 2..N, with the configured noise and bias.
  std::vector<ImuSample> imu_true;      ///< Frames 2..N, exact.
  std::vector<Frame> right;             ///< Stereo right camera (when stereo), same K.
  double stereo_baseline = 0.0;
};

/// Renders a sequence. Deterministic for a given config (seed). Throws ConfigError for a bad
/// config. 40 frames of 640x480 (rendered at 2x) take under 2 s of CPU (measured with
/// write_scene3d included: 2.2 s).
[[nodiscard]] Scene3dSequence generate_scene3d(const Scene3dConfig& config);

/// Where a background (static) pixel `p_prev` of frame index `frame - 1` lands in frame
/// `frame`, from the depth map and the poses; std::nullopt when no depth is stored, the pixel
/// is outside the image or on a moving object, or the point falls behind the camera.
[[nodiscard]] std::optional<cv::Point2d> static_motion(const Scene3dSequence& seq, int frame, cv::Point2d p_prev);

/// Ground-truth disparity of frame `frame` (1-based) of a stereo sequence: f * baseline / z
/// from the left camera's depth map, CV_32F pixels, 0 where nothing was drawn. Empty when the
/// sequence is not stereo or keeps no depth.
[[nodiscard]] cv::Mat stereo_disparity(const Scene3dSequence& seq, int frame);
/// The rig of a stereo sequence (K, baseline, image size), as calib.yaml holds it.
[[nodiscard]] StereoCalib stereo_calib(const Scene3dSequence& seq);

/// Writes a sequence to `outdir` (created): frames as frame_000001.png..., gt.txt (MOT ground
/// truth rows frame,id,left,top,width,height,1,1,1), masks/frame_000001.png..., camera_gt.csv
/// (write_camera_gt_csv: centre and R_world_cam), K.yaml (write_intrinsics), imu.csv
/// (write_imu_csv) and, for stereo, right/frame_000001.png..., disparity/frame_000001.png...
/// (ground truth, KITTI-style 16-bit PNG: write_disparity_png) and calib.yaml
/// (write_stereo_calib: K, baseline); the formats are io/'s. Throws InputError when a file cannot be written.
void write_scene3d(const Scene3dSequence& seq, const std::filesystem::path& outdir);

}  // namespace egotrack
