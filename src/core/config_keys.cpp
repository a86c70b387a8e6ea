#include "egotrack/core/config_keys.hpp"

#include <fmt/format.h>

namespace egotrack {

bool Bounds::contains(double v) const {
  if (!std::isfinite(v)) return false;
  if (zero_ok && v == 0.0) return true;
  if (odd_only && std::fmod(std::abs(v), 2.0) != 1.0) return false;
  const bool above = lo_open ? v > lo : v >= lo;
  const bool below = hi_open ? v < hi : v <= hi;
  return above && below;
}

std::string Bounds::rule() const {
  // The range as a verb and its complement, so that "odd and" / "0 or" can join in.
  std::string verb = "be", what;
  const bool has_lo = std::isfinite(lo), has_hi = std::isfinite(hi);
  if (has_lo && has_hi) {
    verb = "lie";
    what = fmt::format("in {}{}, {}{}", lo_open ? '(' : '[', lo, hi, hi_open ? ')' : ']');
  } else if (has_lo) {
    if (lo == 0.0) {
      what = lo_open ? "positive" : "negative";
      if (!lo_open) verb = "not be";
    } else {
      what = fmt::format("{} {}", lo_open ? "above" : "at least", lo);
    }
  } else if (has_hi) {
    what = fmt::format("{} {}", hi_open ? "below" : "at most", hi);
  } else {
    what = "finite";
  }
  if (!odd_only && !zero_ok) return verb + " " + what;
  // "lie in [a, b]" joins as "in [a, b]", "not be negative" as "not negative".
  const std::string joined = verb == "be" || verb == "lie" ? what : "not " + what;
  std::string out = zero_ok ? "be 0 or " : "be ";
  if (odd_only) out += "odd and ";
  return out + joined;
}

}  // namespace egotrack
