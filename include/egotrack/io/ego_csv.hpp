#pragma once
/// @file ego_csv.hpp
/// The ego-motion CSV: one row per frame with the estimated warp (model, ok, inliers, rms,
/// the 3x3 H_cur_prev and the raw parameters), written atomically (AtomicFile) and read back
/// for scoring against a true ego-motion.

#include <filesystem>
#include <vector>

#include "egotrack/core/types.hpp"
#include "egotrack/io/atomic_file.hpp"

namespace egotrack {

/// One row of an ego-motion CSV.
struct EgoCsvRow {
  int frame = 0;  ///< Frame::index of the current frame (the warp maps the previous to it).
  WarpModelKind model = WarpModelKind::Affine;
  bool ok = false;
  int inliers = 0;
  double rms = 0.0;
  Warp warp;  ///< model, params (a0..a9) and H_cur_prev (h11..h33) as written.
};

/// The CSV row of one frame: `frame` is the current frame's index, `motion` maps the previous
/// frame to it.
[[nodiscard]] EgoCsvRow to_ego_csv_row(int frame, const EgoMotion& motion);

/// Writes the ego-motion CSV: header
/// `frame,model,ok,inliers,rms,h11,h12,h13,h21,h22,h23,h31,h32,h33,a0,...,a9`, then one row
/// per frame from the second on; h is H_cur_prev (for bilinear / pseudo-perspective the
/// closest homography), a0..a9 the raw Warp::params. Numbers with 10 significant digits.
class EgoCsvWriter {
 public:
  /// Writes the header. Throws InputError naming the file when it cannot be created.
  explicit EgoCsvWriter(const std::filesystem::path& path);
  /// One row: `frame` is the current frame's index, `motion` maps the previous frame to it.
  void write(int frame, const EgoMotion& motion);
  void write(const EgoCsvRow& row);
  void flush();
  /// Completes the file (renames it into place). Idempotent.
  void close();
  [[nodiscard]] const std::filesystem::path& path() const { return file_.path(); }

 private:
  AtomicFile file_;
};

/// Reads an ego-motion CSV written by EgoCsvWriter (the a0..a9 columns may be absent: then
/// params are taken from h for homography/affine/similarity models). Throws InputError
/// "<file>:<line>: <problem>" on a bad header or row.
[[nodiscard]] std::vector<EgoCsvRow> read_ego_csv(const std::filesystem::path& path);

}  // namespace egotrack
