#pragma once
/// @file enum_names.hpp
/// One list of names per enum: the command line, the YAML codec, help texts and error
/// messages all read it, so a new enumerator is one line beside its enum.
///
/// An enum opts in by specialising EnumNames next to its definition:
///
///     template <>
///     struct EnumNames<FeatureKind> {
///       static constexpr std::string_view what = "features";  // for messages
///       static constexpr std::array<std::pair<FeatureKind, std::string_view>, 3> names{{
///           {FeatureKind::Klt, "klt"}, {FeatureKind::Orb, "orb"}, {FeatureKind::Sift, "sift"}}};
///     };

#include <array>
#include <optional>
#include <string>
#include <string_view>
#include <type_traits>
#include <utility>

#include "egotrack/core/error.hpp"

namespace egotrack {

/// Specialised per enum with `what` (a noun for messages) and `names` (every enumerator with
/// its command-line name, in the order help texts list them).
template <class E>
struct EnumNames;

/// An enum with a list of names.
template <class E>
concept NamedEnum = std::is_enum_v<E> && requires {
  { EnumNames<E>::what } -> std::convertible_to<std::string_view>;
  EnumNames<E>::names.size();
};

/// The command-line name of `value` ("unknown" for a value outside the list).
template <NamedEnum E>
[[nodiscard]] constexpr std::string_view to_string(E value) {
  for (const auto& [e, name] : EnumNames<E>::names) {
    if (e == value) return name;
  }
  return "unknown";
}

/// The enumerator called `name`, or nullopt.
template <NamedEnum E>
[[nodiscard]] constexpr std::optional<E> enum_from_string(std::string_view name) {
  for (const auto& [e, n] : EnumNames<E>::names) {
    if (n == name) return e;
  }
  return std::nullopt;
}

/// Every name, joined for a sentence: "klt, orb or sift".
template <NamedEnum E>
[[nodiscard]] std::string enum_choices(std::string_view last_separator = " or ") {
  std::string out;
  const auto& names = EnumNames<E>::names;
  for (std::size_t i = 0; i < names.size(); ++i) {
    if (i > 0) out += i + 1 == names.size() ? last_separator : std::string_view(", ");
    out += names[i].second;
  }
  return out;
}

/// The enumerator called `name`. Throws ConfigError "unknown <what> '<name>' (expected a, b or
/// c)" otherwise.
template <NamedEnum E>
[[nodiscard]] E parse_enum(std::string_view name) {
  if (auto e = enum_from_string<E>(name)) return *e;
  throw ConfigError("unknown " + std::string(EnumNames<E>::what) + " '" + std::string(name) + "' (expected " +
                    enum_choices<E>() + ")");
}

}  // namespace egotrack
