#pragma once
/// @file failed_motion.hpp (private)
/// The EgoMotion of an estimate that could not be made, as every estimator reports it.

#include <string>
#include <utility>

#include "egotrack/core/types.hpp"

namespace egotrack {

/// ok = false, the identity warp of `model`, `matches` correspondences and why (`message`).
[[nodiscard]] inline EgoMotion failed_motion(WarpModelKind model, std::string message, int matches) {
  EgoMotion e;
  e.warp = Warp::identity(model);
  e.ok = false;
  e.matches = matches;
  e.message = std::move(message);
  return e;
}

}  // namespace egotrack
