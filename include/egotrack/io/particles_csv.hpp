#pragma once
/// @file particles_csv.hpp
/// The particles file: every processed frame's particles (position and weight), written by
/// `egotrack track --particles-out` and read by `egotrack eval --particles` for particle
/// precision. Text, written atomically (AtomicFile):
///
///     # egotrack particles, frame size 854x480
///     frame,x,y,weight
///     2,412.25,230.5,0.000812
///
/// Positions in the input's pixels (pixel centres at integers), weights as the filter holds
/// them (normalised per frame). A frame without particles (the first) has no rows.

#include <filesystem>
#include <span>
#include <vector>

#include <opencv2/core.hpp>

#include "egotrack/core/types.hpp"
#include "egotrack/io/atomic_file.hpp"

namespace egotrack {

/// One frame's particles as read back (only x, y and weight are stored).
struct ParticleFrame {
  int frame = 0;  ///< Frame::index.
  std::vector<Particle> particles;
};

/// A particles file: the frame size the positions are in, and the frames in file order.
struct ParticleLog {
  cv::Size size;
  std::vector<ParticleFrame> frames;
};

/// Writes the particles file. Precondition: frames are written in increasing order.
class ParticleCsvWriter {
 public:
  /// Writes the header; `size` is the frame size the positions are in. Throws InputError
  /// naming the file when it cannot be created.
  ParticleCsvWriter(const std::filesystem::path& path, cv::Size size);
  /// One frame's particles, positions multiplied by `scale` (the processed frame's pixels to
  /// the input's, --resize).
  void write(int frame, std::span<const Particle> particles, cv::Point2d scale = {1, 1});
  void flush();
  /// Completes the file (renames it into place). Idempotent.
  void close();
  [[nodiscard]] const std::filesystem::path& path() const { return file_.path(); }
  [[nodiscard]] const std::filesystem::path& part_path() const { return file_.part_path(); }

 private:
  AtomicFile file_;
};

/// Reads a particles file. Throws InputError "<file>:<line>: <problem>" on a missing size
/// line or header, a bad row, a negative weight, or frames out of order.
[[nodiscard]] ParticleLog read_particles_csv(const std::filesystem::path& path);

}  // namespace egotrack
