#pragma once
/// @file mot.hpp
/// MOTChallenge box files: tracks, detections and ground truth, written atomically
/// (AtomicFile) and read back with errors that name the file and line.
///
/// Box convention in every file we write and read: `left,top,width,height` in pixels of the
/// frame, left/top 0-based as in cv::Rect (pixel (0, 0) is the top-left pixel). Official
/// MOTChallenge files count pixels from 1; we do not shift (a 1 px offset that is the same
/// for ground truth and results, so scores are unaffected when both come from egotrack).

#include <filesystem>
#include <vector>

#include "egotrack/core/types.hpp"
#include "egotrack/io/atomic_file.hpp"

namespace egotrack {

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

}  // namespace egotrack
