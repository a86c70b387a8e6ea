#pragma once
/// @file planar_scene.hpp
/// Synthetic sequences with exact ground truth: a procedural textured background seen through
/// a known per-frame camera warp, with independently moving textured objects on top.
///
/// The background lives on a canvas larger than the frame; frame i shows it through the warp
/// G_i (canvas -> frame). The true ego-motion between frames i and i+1 is
/// G_{i+1} * G_i^{-1}. Similarity camera motions (pan, zoom, rotate, shake, mixed) give a
/// similarity; `Forward` renders ONE slanted textured plane through a pinhole camera that moves
/// towards it, so the frame-to-frame map is an exact homography with real perspective terms.
/// Everything is deterministic from `SynthConfig::seed` (cv::RNG, no global state).

#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include <opencv2/core.hpp>

#include "egotrack/core/enum_names.hpp"
#include "egotrack/core/types.hpp"

namespace egotrack {

/// How the synthetic camera moves.
enum class CameraMotion {
  Pan,      ///< Smooth translation, ~1-4 px per frame.
  Zoom,     ///< Smooth zoom in and out, <= ~1.5% per frame, with a slight drift.
  Rotate,   ///< Rotation about the frame centre, <= 1 degree per frame.
  Shake,    ///< Hand-held jitter: random translation (~2 px) and small rotation (<= 0.5 deg).
  Forward,  ///< Pinhole camera moving towards a slanted plane: a true homography.
  Mixed,    ///< Pan + zoom + rotate combined smoothly.
  /// Big steps between frames (a low frame rate, a jerky hand-held camera, a turning robot
  /// head): each frame the view jumps 20-40 px in a random direction and turns by up to 10
  /// degrees (times camera_speed), pulled back so the path stays bounded.
  Jump
};

template <>
struct EnumNames<CameraMotion> {
  static constexpr std::string_view what = "camera motion";
  static constexpr std::array<std::pair<CameraMotion, std::string_view>, 7> names{
      {{CameraMotion::Pan, "pan"},
       {CameraMotion::Zoom, "zoom"},
       {CameraMotion::Rotate, "rotate"},
       {CameraMotion::Shake, "shake"},
       {CameraMotion::Forward, "forward"},
       {CameraMotion::Mixed, "mixed"},
       {CameraMotion::Jump, "jump"}}};
};

/// What to generate. Validated by generate_synthetic (ConfigError naming the key).
struct SynthConfig {
  int frames = 60;                         ///< Number of frames, >= 2.
  int objects = 3;                         ///< Independently moving objects, >= 0.
  CameraMotion camera = CameraMotion::Mixed;
  cv::Size size{320, 240};                 ///< Frame size, each side in [32, 4096].
  unsigned seed = 1;                       ///< Same seed, same bytes.
  double noise_sigma = 1.5;                ///< Std of the Gaussian sensor noise, grey levels (>= 0).
  /// Object size range as a share of the frame width (each side of the object's box when
  /// it is first planned), 0 < min <= max <= 0.5.
  double object_size_min = 0.08;
  double object_size_max = 0.20;
  /// Object speed range relative to the scene, pixels per frame, 0 <= min <= max.
  double object_speed_min = 1.0;
  double object_speed_max = 4.0;
  /// Objects move along arcs: each turns at a constant rate drawn from [-max, max], degrees
  /// per frame, in [0, 10] (0 = straight lines).
  double object_turn_max = 1.0;
  /// Scales the camera motion (1 = the realistic defaults above; 0 = static camera), >= 0.
  double camera_speed = 1.0;
  /// Contrast between object and background texture, in [0, 1]: 0 = objects drawn from the
  /// same texture statistics as the background, 1 = strongly distinct colours.
  double object_contrast = 0.6;
  /// A photo to use as the background instead of the procedural texture (empty = procedural):
  /// scaled to cover the canvas (aspect kept, centre crop), so real image statistics (smooth
  /// areas, edges, repeated structure) are seen through the same exact camera warps.
  std::filesystem::path background;
  /// Contrast of the background around its mean grey, in (0, 1]: 1 = as made (or as the
  /// photo is); small values give a weakly textured background.
  double background_contrast = 1.0;
};

/// A generated sequence with its ground truth.
///
/// Invariants: frames[i].index == i + 1; each frame has color (CV_8UC3) and gray (CV_8UC1)
/// of SynthConfig::size; ego_truth.size() == frames.size() - 1 and ego_truth[i] maps a pixel
/// of frames[i] to frames[i + 1] (model Similarity or Homography; params and H_cur_prev
/// agree, so Warp::map(p) == H_cur_prev * p); ground_truth holds one BoxRecord(frame, id,
/// box, conf, 1) per frame and visible object (ids from 1; box = the pixels its mask covers
/// at least half), sorted by frame then id; conf is 1 when at least 30% of the object is
/// inside the frame, else 0: an ignore row (MOTChallenge), which evaluate() neither rewards
/// nor penalises detections on.
struct SynthSequence {
  std::vector<Frame> frames;            ///< Frame::index 1..N, color + gray.
  std::vector<BoxRecord> ground_truth;  ///< MOT gt rows, ids from 1.
  std::vector<Warp> ego_truth;          ///< ego_truth[i]: frames[i] -> frames[i+1].
  SynthConfig config;                   ///< What it was generated from.
};

/// Checks a config; throws ConfigError naming the key ("synth.frames (1) must be at least 2").
void validate(const SynthConfig& config);

/// Generates a sequence. Throws ConfigError (naming the key, e.g. "synth.frames") for a bad
/// config. Deterministic: the same config gives the same bytes.
[[nodiscard]] SynthSequence generate_synthetic(const SynthConfig& config);

/// How write_synthetic stores the frames.
struct SynthWriteOptions {
  std::string extension = "png";  ///< "png" or "jpg".
  int jpeg_quality = 90;          ///< For "jpg", in [1, 100].
};

/// Writes frames as `frame_000001.<ext>` ..., the ground truth as `gt.txt` (MOTChallenge gt
/// rows) and the ego-motion truth as `ego_gt.csv` (ego CSV, one row per frame from the second
/// on) into `outdir`, creating it. Frame files of an earlier run there (frame_NNNNNN.png/.jpg)
/// are removed first, so the folder holds exactly this sequence. Throws InputError naming the file when writing fails.
void write_synthetic(const SynthSequence& sequence, const std::filesystem::path& outdir,
                     const SynthWriteOptions& options = {});

}  // namespace egotrack
