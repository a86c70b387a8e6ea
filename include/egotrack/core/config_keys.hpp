#pragma once
/// @file config_keys.hpp
/// How a stage describes its configuration keys, once, beside its config struct.
///
/// Every config struct `S` of a stage has a `describe` function template next to it:
///
///     template <class Keys>
///     void describe(Keys& k, FeatureConfig& c) {
///       k(c.kind, "kind", "Where correspondences come from.");
///       k(c.max_features, "max_features", "Corners per frame.", at_least(8));
///       k(c.klt_window, "klt_window", "Lucas-Kanade window side, pixels.", at_least(3).odd());
///       k.rule(c.detect_level <= c.klt_levels, "detect_level", "not exceed {klt_levels}");
///     }
///
/// and, when it nests another struct, `k.section(c.features, "features", "doc")`. Everything
/// that deals with keys walks this one description with its own `Keys` visitor: validate()
/// (bounds and rules, messages naming the full key), the YAML reader and writer, `--set`, the
/// docs table (docs/configuration.md) and the key list of egotrack/config.hpp. So a new key is
/// one line in its stage, and nothing else changes.
///
/// The visitor protocol (what a `Keys` type offers):
/// - `k(field, name, doc)` and `k(field, name, doc, bounds)` for a key; fields are int,
///   unsigned, double, bool, std::string, std::vector<int> or a NamedEnum (enum_names.hpp);
///   bounds apply to numbers only. A double without bounds must still be finite. Bounds also
///   mark sizes in the scene's pixels (`.scales()`), which follow the working width.
/// - `k.section(sub, name, doc)` for a nested struct with its own describe().
/// - `k.rule(ok, name, text)` for a rule across keys, after the keys it reads: when `ok` is
///   false, validate() says "<key> (<value>) must <text>", with each `{other}` in the text
///   replaced by "<other's full key> (<its value>)".
/// Each config struct also carries `static constexpr std::string_view key_path`, its place
/// in the configuration file ("ego.features"), so that validating it alone names full keys.

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace egotrack {

/// The range a numeric key must lie in, checked by validate() and stated in its message.
/// Doubles must also be finite.
struct Bounds {
  double lo = -HUGE_VAL;
  double hi = HUGE_VAL;
  bool lo_open = false;   ///< lo itself is outside.
  bool hi_open = false;   ///< hi itself is outside.
  bool odd_only = false;  ///< Kernel and window sides: the value must be odd.
  bool zero_ok = false;   ///< 0 is accepted besides the range ("0 = off").
  /// A size in the scene's pixels: 1 for a length or a speed, 2 for an area, 0 for anything
  /// else. Such keys hold at TrackerConfig::pixel_scale_width and scale with the working
  /// width as width^size_power (scaled_to_width in egotrack/tracker.hpp).
  int size_power = 0;

  /// The same bounds, with odd values only.
  [[nodiscard]] constexpr Bounds odd() const {
    Bounds b = *this;
    b.odd_only = true;
    return b;
  }
  /// The same bounds, with 0 accepted as "off".
  [[nodiscard]] constexpr Bounds or_zero() const {
    Bounds b = *this;
    b.zero_ok = true;
    return b;
  }
  /// The same bounds, for a length or speed in the scene's pixels (scales with the width).
  [[nodiscard]] constexpr Bounds scales() const {
    Bounds b = *this;
    b.size_power = 1;
    return b;
  }
  /// The same bounds, for an area in the scene's pixels (scales with the width squared).
  [[nodiscard]] constexpr Bounds scales_as_area() const {
    Bounds b = *this;
    b.size_power = 2;
    return b;
  }
  /// Whether `v` is finite and inside (NaN never is).
  [[nodiscard]] bool contains(double v) const;
  /// What a value must do, for messages: "lie in (0, 1]", "be at least 8", "be 0 or odd and
  /// at least 3".
  [[nodiscard]] std::string rule() const;
};

/// [lo, hi].
[[nodiscard]] constexpr Bounds in(double lo, double hi) { return Bounds{lo, hi}; }
/// (lo, hi).
[[nodiscard]] constexpr Bounds in_open(double lo, double hi) { return Bounds{lo, hi, true, true}; }
/// (lo, hi].
[[nodiscard]] constexpr Bounds in_open_closed(double lo, double hi) { return Bounds{lo, hi, true, false}; }
/// [lo, hi).
[[nodiscard]] constexpr Bounds in_closed_open(double lo, double hi) { return Bounds{lo, hi, false, true}; }
/// [lo, inf).
[[nodiscard]] constexpr Bounds at_least(double lo) { return Bounds{lo}; }
/// (0, inf).
[[nodiscard]] constexpr Bounds positive() { return Bounds{0.0, HUGE_VAL, true}; }
/// [0, inf).
[[nodiscard]] constexpr Bounds non_negative() { return Bounds{0.0}; }
/// [0, 1]: a share or a probability.
[[nodiscard]] constexpr Bounds share() { return Bounds{0.0, 1.0}; }

/// What a key holds, for documentation and for tests that vary every key.
enum class ValueKind : std::uint8_t {
  Integer,      ///< int
  Unsigned,     ///< unsigned int
  Number,       ///< double
  Boolean,      ///< true / false
  Choice,       ///< an enum, by its command-line name (see ConfigKey::choices)
  IntegerList,  ///< a YAML sequence of int, e.g. [1, 2]
  Text,         ///< a string
};

/// One leaf key of a configuration, as its stage describes it.
struct ConfigKey {
  std::string key;                   ///< Full dotted path, e.g. "filter.n_max".
  std::string doc;                   ///< One line: what the value means.
  ValueKind kind = ValueKind::Integer;
  std::vector<std::string> choices;  ///< The accepted names when kind == Choice, else empty.
  std::string bounds;                ///< Bounds::rule() of a bounded number, else empty.
  int size_power = 0;                ///< Bounds::size_power: 1 or 2 when it scales with the width.
};

/// One nested map of a configuration (a config struct).
struct ConfigSection {
  std::string key;         ///< Full dotted path, e.g. "ego.features"; "" for the root.
  std::string doc;         ///< One line.
  std::size_t fields = 0;  ///< Data members of the struct (counted at compile time).
};

}  // namespace egotrack
