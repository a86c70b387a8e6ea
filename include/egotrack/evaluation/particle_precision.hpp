#pragma once
/// @file particle_precision.hpp
/// Particle precision: the share of the particle filter's weight that lies on moving objects,
/// per frame and overall, from object masks. The filter's own quality apart from its boxes,
/// and the number that shows seed 001's failure (particles sticking to compensation errors).
/// Definitions: docs/evaluation.md.

#include <span>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "egotrack/core/types.hpp"
#include "egotrack/io/object_masks.hpp"
#include "egotrack/io/particles_csv.hpp"

namespace egotrack {

/// One frame's particle weight: all of it, and the part on object pixels.
struct ParticleWeightOnMask {
  double total = 0.0;
  double on_objects = 0.0;
  /// on_objects / total; 0 when total is 0.
  [[nodiscard]] double precision() const { return total > 0 ? on_objects / total : 0.0; }
};

/// The weight of `particles` that falls on non-zero pixels of `mask` (CV_8U). A particle is on
/// the pixel whose centre is nearest (pixel centres at integer coordinates); particles outside
/// the mask count in the total, not on objects. Throws std::invalid_argument when `mask` is
/// not CV_8U single-channel.
[[nodiscard]] ParticleWeightOnMask weight_on_mask(std::span<const Particle> particles, const cv::Mat& mask);

/// One scored frame.
struct ParticlePrecisionFrame {
  int frame = 0;
  int particles = 0;
  double weight = 0.0;      ///< Total particle weight (1 for the filter's normalised weights).
  double on_objects = 0.0;  ///< Weight on object pixels.
  double precision = 0.0;   ///< on_objects / weight.
};

/// Particle precision over a sequence.
struct ParticlePrecisionReport {
  std::vector<ParticlePrecisionFrame> per_frame;  ///< Frames with particles and a mask, in order.
  /// Sum of on_objects over sum of weight over the scored frames: the per-frame precisions'
  /// mean weighted by each frame's total weight (their plain mean for normalised weights).
  double precision = 0.0;
  std::vector<int> without_mask;       ///< Frames with particles but no mask: skipped.
  std::vector<int> without_particles;  ///< Masks of frames without particles (the first frame, ...).
};

/// Scores `log` against `masks` (list_object_masks), reading each mask of a frame with
/// particles. Throws InputError naming the mask file and both sizes when a mask's size is not
/// the particles' frame size, and read_object_mask's errors.
[[nodiscard]] ParticlePrecisionReport particle_precision(const ParticleLog& log,
                                                         const std::vector<ObjectMaskFile>& masks);

/// The report as one JSON object (text): precision, frames, frames_without_mask,
/// frames_without_particles and, with `per_frame`, one row per scored frame.
[[nodiscard]] std::string particle_precision_json(const ParticlePrecisionReport& report, bool per_frame);

/// Frame numbers as ranges ("2-19, 21, 40-41"), for messages.
[[nodiscard]] std::string frame_ranges(const std::vector<int>& frames);

}  // namespace egotrack
