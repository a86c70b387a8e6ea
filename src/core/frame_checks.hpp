#pragma once
// The checks every per-frame pipeline makes on the frame it is given.

#include <string>
#include <string_view>

#include "egotrack/core/error.hpp"
#include "egotrack/core/types.hpp"

namespace egotrack {

/// Throws InputError when `frame` is empty, or when `prev` is not empty and the sizes differ
/// (a sequence keeps the size of its first frame).
inline void check_next_frame(const Frame& prev, const Frame& frame, std::string_view who) {
  if (frame.empty()) throw InputError(std::string(who) + ": frame " + std::to_string(frame.index) + " is empty");
  if (!prev.empty() && prev.size() != frame.size()) {
    throw InputError(frame.source + ": frame size " + std::to_string(frame.size().width) + "x" +
                     std::to_string(frame.size().height) + " differs from the first frame's " +
                     std::to_string(prev.size().width) + "x" + std::to_string(prev.size().height));
  }
}

}  // namespace egotrack
