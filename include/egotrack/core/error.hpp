#pragma once
/// @file error.hpp
/// Exceptions thrown at API boundaries. Expected failures (too few features, a blank frame)
/// are values (EgoMotion::ok = false), never exceptions.

#include <stdexcept>
#include <string>

namespace egotrack {

/// Bad input data: a missing or empty folder, an unreadable image or video, frames of
/// changing size, a malformed file. The message names the file and the problem.
struct InputError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

/// A configuration value out of range, or an unknown name. The message names the key.
struct ConfigError : std::invalid_argument {
  using std::invalid_argument::invalid_argument;
};

}  // namespace egotrack
