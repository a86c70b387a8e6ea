#pragma once
/// @file io.hpp
/// File formats: MOTChallenge box files (tracks and ground truth) and the ego-motion CSV,
/// written under a temporary name and renamed into place when complete.
///
/// Box convention in every file we write and read: `left,top,width,height` in pixels of the
/// frame, left/top 0-based as in cv::Rect (pixel (0, 0) is the top-left pixel). Official
/// MOTChallenge files count pixels from 1; we do not shift (a 1 px offset that is the same
/// for ground truth and results, so scores are unaffected when both come from egotrack).

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "egotrack/core/types.hpp"

namespace egotrack {

/// A file written as "<path>.part" and renamed to `path` by commit().
///
/// Invariant: `path` only ever holds a complete file. Destroying an AtomicFile without
/// commit() (an exception, an interrupted run) flushes and closes the part file and KEEPS it:
/// the data of an interrupted run is not lost, and is never mistaken for a complete file.
/// Committing from the destructor would be wrong: during unwinding the data is incomplete.
class AtomicFile {
 public:
  /// Opens "<path>.part" for writing (truncating). Throws InputError naming the file when it
  /// cannot be opened (e.g. the folder does not exist).
  explicit AtomicFile(std::filesystem::path path);
  ~AtomicFile();
  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;
  AtomicFile(AtomicFile&&) noexcept;
  AtomicFile& operator=(AtomicFile&&) = delete;

  /// The stream to write to. Precondition: not committed.
  [[nodiscard]] std::ofstream& stream() { return out_; }
  /// Pushes written data to the part file (so an interrupted run keeps it).
  /// Throws InputError when the write failed (disk full).
  void flush();
  /// Flushes, closes and renames the part file to `path()`, replacing it. Idempotent.
  /// Throws InputError naming the file when writing or renaming fails.
  void commit();
  [[nodiscard]] bool committed() const { return committed_; }
  [[nodiscard]] const std::filesystem::path& path() const { return path_; }
  [[nodiscard]] const std::filesystem::path& part_path() const { return part_; }

 private:
  std::filesystem::path path_, part_;
  std::ofstream out_;
  bool committed_ = false;
  bool moved_ = false;
};

/// Writes MOTChallenge rows, one per box, flushing on demand.
///
/// Results rows: `frame,id,left,top,width,height,conf,-1,-1,-1`; ground-truth rows:
/// `frame,id,left,top,width,height,conf,class,1` (conf 1 = considered, class 1 = pedestrian,
/// visibility 1). Boxes with 2 decimals, confidences with 4.
class MotWriter {
 public:
  enum class Kind { Results, GroundTruth };
  /// Throws InputError naming the file when it cannot be created.
  explicit MotWriter(const std::filesystem::path& path, Kind kind = Kind::Results);
  void write(const BoxRecord& record);
  void write(const std::vector<BoxRecord>& records);
  /// Makes all rows so far durable in "<path>.part" (call once per frame).
  void flush();
  /// Completes the file: renames it into place. Idempotent; no writes after it.
  void close();
  [[nodiscard]] const std::filesystem::path& path() const { return file_.path(); }

 private:
  AtomicFile file_;
  Kind kind_;
};

/// Writes `records` as a complete MOTChallenge results file (10 columns).
void write_mot(const std::filesystem::path& path, const std::vector<BoxRecord>& records);
/// Writes `records` as a complete MOTChallenge ground-truth file (9 columns).
void write_ground_truth(const std::filesystem::path& path, const std::vector<BoxRecord>& records);

/// Reads a MOTChallenge file: results (10 columns: conf, x, y, z; object_class = -1),
/// ground truth (9 columns: conf, class, visibility — MOT16/17 — or 8: conf, class),
/// or bare boxes (6 columns: conf 1, class -1; 7: conf). Comma separated, spaces allowed,
/// blank lines and lines starting with '#' skipped. Rows keep the file's order.
/// Throws InputError "<file>:<line>: <problem>" on a malformed row, and naming the file when
/// it cannot be read.
[[nodiscard]] std::vector<BoxRecord> read_mot(const std::filesystem::path& path);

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
