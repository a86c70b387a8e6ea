#pragma once
/// @file error.hpp
/// Exceptions thrown at API boundaries. Expected failures (too few features, a blank frame)
/// are values (EgoMotion::ok = false), never exceptions.

#include <stdexcept>
#include <string>
#include <utility>

namespace egotrack {

/// Bad input data: a missing or empty folder, an unreadable image or video, frames of
/// changing size, a malformed file. The message names the file and the problem.
struct InputError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

/// A configuration value out of range, or an unknown name. The message names the key.
struct ConfigError : std::invalid_argument {
  using std::invalid_argument::invalid_argument;
  /// With the full key the message is about ("ego.features.klt_window"), so that a file
  /// reader can point at the line that set it.
  ConfigError(const std::string& message, std::string key) : std::invalid_argument(message), key_(std::move(key)) {}
  /// The full key, or empty when the error is not about one key.
  [[nodiscard]] const std::string& key() const noexcept { return key_; }

 private:
  std::string key_;
};

}  // namespace egotrack
