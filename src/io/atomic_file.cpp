#include "egotrack/io/atomic_file.hpp"

#include <system_error>

#include <fmt/format.h>

#include "egotrack/core/error.hpp"

namespace egotrack {

AtomicFile::AtomicFile(std::filesystem::path path) : path_(std::move(path)) {
  part_ = path_;
  part_ += ".part";
  out_.open(part_, std::ios::out | std::ios::trunc | std::ios::binary);
  if (!out_) throw InputError(fmt::format("{}: cannot create file", part_.string()));
}

AtomicFile::AtomicFile(AtomicFile&& other) noexcept
    : path_(std::move(other.path_)), part_(std::move(other.part_)), out_(std::move(other.out_)),
      committed_(other.committed_) {
  other.moved_ = true;
}

AtomicFile::~AtomicFile() {
  // Keep the part file of an interrupted run (see the class comment); never throw.
  if (!moved_ && !committed_ && out_.is_open()) {
    out_.flush();
    out_.close();
  }
}

void AtomicFile::flush() {
  if (committed_) return;
  out_.flush();
  if (!out_) throw InputError(fmt::format("{}: write failed", part_.string()));
}

void AtomicFile::commit() {
  if (committed_) return;
  out_.flush();
  const bool good = static_cast<bool>(out_);
  out_.close();
  if (!good || out_.fail()) throw InputError(fmt::format("{}: write failed", part_.string()));
  std::error_code ec;
  std::filesystem::rename(part_, path_, ec);
  if (ec) throw InputError(fmt::format("{}: cannot rename to {}: {}", part_.string(), path_.string(), ec.message()));
  committed_ = true;
}

}  // namespace egotrack
