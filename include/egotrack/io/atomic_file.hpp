#pragma once
/// @file atomic_file.hpp
/// A file that only ever appears complete: written under a temporary name and renamed into
/// place when done, so an interrupted run never leaves a truncated file under the real name.

#include <filesystem>
#include <fstream>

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

}  // namespace egotrack
