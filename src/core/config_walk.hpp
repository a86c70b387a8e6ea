#pragma once
// Visitors over the stages' describe() functions (egotrack/core/config_keys.hpp): the key
// walker every codec is built on, and the checker behind each stage's validate().

#include <algorithm>
#include <cmath>
#include <concepts>
#include <cstddef>
#include <stdexcept>
#include <string>
#include <string_view>
#include <type_traits>
#include <utility>
#include <vector>

#include <fmt/format.h>

#include "egotrack/core/config_keys.hpp"
#include "egotrack/core/enum_names.hpp"
#include "egotrack/core/error.hpp"

namespace egotrack::config_walk {

// ---------------------------------------------------------------------------------------------
// Compile-time data-member count of an aggregate: the largest N for which T{x1, ..., xN}
// compiles with x convertible to anything. It lets the key list carry each section's member
// count, so a test proves that every field has a key (a struct that gains a member no longer
// matches its description). A base class counts as one member.
struct AnyField {
  template <class T>
  operator T() const;  // NOLINT: implicit on purpose; only used in unevaluated contexts
};

template <class T, std::size_t... I>
constexpr bool brace_initializable(std::index_sequence<I...> /*unused*/) {
  return requires { T{(static_cast<void>(I), AnyField{})...}; };
}

template <class T, std::size_t N = 0>
constexpr std::size_t field_count() {
  static_assert(std::is_aggregate_v<T>, "config structs must be aggregates");
  if constexpr (N < 80 && brace_initializable<T>(std::make_index_sequence<N + 1>{})) {
    return field_count<T, N + 1>();
  } else {
    return N;
  }
}

/// "a.b" from "a" and "b"; "b" when the prefix is empty.
inline std::string join_key(std::string_view prefix, std::string_view name) {
  return prefix.empty() ? std::string(name) : fmt::format("{}.{}", prefix, name);
}

/// A value as messages show it: numbers as fmt writes them, enums by name, lists in brackets.
template <class T>
std::string value_text(const T& v) {
  if constexpr (std::is_same_v<T, bool>) {
    return v ? "true" : "false";
  } else if constexpr (NamedEnum<T>) {
    return std::string(to_string(v));
  } else if constexpr (std::is_same_v<T, std::vector<int>>) {
    return fmt::format("[{}]", fmt::join(v, ", "));
  } else {
    return fmt::format("{}", v);
  }
}

template <class T>
constexpr bool is_number = std::is_arithmetic_v<T> && !std::is_same_v<T, bool>;

/// Walks a description, calling on_key(full_key, field, doc, bounds) for each key and
/// on_section(full_key, doc, fields) for each nested struct before its keys. Rules are skipped.
template <class OnKey, class OnSection>
class KeyWalker {
 public:
  KeyWalker(std::string prefix, OnKey& on_key, OnSection& on_section)
      : prefix_(std::move(prefix)), on_key_(on_key), on_section_(on_section) {}

  template <class T>
  void operator()(T& field, std::string_view name, std::string_view doc, const Bounds& bounds = {}) {
    on_key_(join_key(prefix_, name), field, doc, bounds);
  }

  template <class S>
  void section(S& sub, std::string_view name, std::string_view doc) {
    std::string path = join_key(prefix_, name);
    if constexpr (requires { S::key_path; }) {
      // A struct validated alone names its keys by key_path; it must be where it sits.
      if (path != S::key_path) {
        throw std::logic_error(fmt::format("config description: section '{}' declares key_path '{}'", path, S::key_path));
      }
    }
    on_section_(std::as_const(path), doc, field_count<S>());
    KeyWalker inner(std::move(path), on_key_, on_section_);
    describe(inner, sub);
  }

  void rule(bool /*ok*/, std::string_view /*name*/, std::string_view /*text*/) {}

 private:
  std::string prefix_;
  OnKey& on_key_;
  OnSection& on_section_;
};

/// Walks `config`'s description under `prefix` (its keys get "<prefix>.<name>").
template <class C, class OnKey, class OnSection>
void walk_keys(C& config, std::string prefix, OnKey&& on_key, OnSection&& on_section) {
  KeyWalker<std::remove_reference_t<OnKey>, std::remove_reference_t<OnSection>> walker(std::move(prefix), on_key,
                                                                                         on_section);
  describe(walker, config);
}

/// The validating visitor: throws ConfigError (with the full key) at the first value outside
/// its bounds or rule.
class KeyChecker {
 public:
  explicit KeyChecker(std::string prefix) : prefix_(std::move(prefix)) {}

  template <class T>
  void operator()(T& field, std::string_view name, std::string_view /*doc*/, const Bounds& bounds = {}) {
    values_.emplace_back(std::string(name), value_text(field));
    if constexpr (is_number<T>) {
      const auto v = static_cast<double>(field);
      if (!bounds.contains(v)) fail(name, values_.back().second, std::isfinite(v) ? bounds.rule() : "be a finite number");
    }
  }

  template <class S>
  void section(S& sub, std::string_view name, std::string_view /*doc*/) {
    KeyChecker inner(join_key(prefix_, name));
    describe(inner, sub);
  }

  void rule(bool ok, std::string_view name, std::string_view text) {
    if (ok) return;
    std::string expanded;
    for (std::size_t i = 0; i < text.size(); ++i) {
      const std::size_t close = text[i] == '{' ? text.find('}', i) : std::string_view::npos;
      if (close == std::string_view::npos) {
        expanded += text[i];
        continue;
      }
      const std::string_view other = text.substr(i + 1, close - i - 1);
      expanded += fmt::format("{} ({})", join_key(prefix_, other), value_of(other));
      i = close;
    }
    fail(name, value_of(name), expanded);
  }

 private:
  [[noreturn]] void fail(std::string_view name, std::string_view value, std::string_view rule) const {
    const std::string key = join_key(prefix_, name);
    throw ConfigError(fmt::format("{} ({}) must {}", key, value, rule), key);
  }

  [[nodiscard]] std::string value_of(std::string_view name) const {
    for (const auto& [n, v] : values_) {
      if (n == name) return v;
    }
    throw std::logic_error(fmt::format("config description: rule names '{}' before (or without) its key",
                                       join_key(prefix_, name)));
  }

  std::string prefix_;
  std::vector<std::pair<std::string, std::string>> values_;  // this section's keys so far
};

/// validate() of a stage's config struct: checks every key and rule of its description,
/// naming keys under C::key_path.
template <class C>
void check_keys(const C& config) {
  C copy = config;  // describe() takes the struct by reference for every visitor
  KeyChecker checker{std::string(C::key_path)};
  describe(checker, copy);
}

/// The visitor behind scaled_to_width: multiplies every key that is a size in the scene's
/// pixels (Bounds::size_power > 0) by scale^size_power. Integers round (odd ones to the
/// nearest odd value) and every result is brought back inside its bounds, so the scaled
/// configuration validates whenever the original did.
class SizeScaler {
 public:
  explicit SizeScaler(double scale) : scale_(scale) {}

  template <class T>
  void operator()(T& field, std::string_view /*name*/, std::string_view /*doc*/, const Bounds& bounds = {}) {
    if constexpr (is_number<T>) {
      if (bounds.size_power == 0) return;
      if (bounds.zero_ok && field == T{}) return;  // "0 = off" stays off
      double v = static_cast<double>(field) * std::pow(scale_, bounds.size_power);
      if constexpr (std::is_integral_v<T>) {
        // The nearest admissible integer inside the bounds (odd ones step by 2).
        const bool odd = bounds.odd_only;
        v = odd ? 2.0 * std::round((v - 1.0) / 2.0) + 1.0 : std::round(v);
        const double step = odd ? 2.0 : 1.0;
        while (!bounds.contains(v) && std::isfinite(bounds.lo) && v <= bounds.lo) v += step;
        while (!bounds.contains(v) && std::isfinite(bounds.hi) && v >= bounds.hi) v -= step;
      } else {
        if (std::isfinite(bounds.hi)) v = std::min(v, bounds.hi);
        if (std::isfinite(bounds.lo)) v = std::max(v, bounds.lo);
        // Clamped onto an open bound (positive()): not admissible, so the value stays unscaled.
        if (!bounds.contains(v)) v = static_cast<double>(field);
      }
      field = static_cast<T>(v);
    }
  }

  template <class S>
  void section(S& sub, std::string_view /*name*/, std::string_view /*doc*/) {
    describe(*this, sub);
  }

  void rule(bool /*ok*/, std::string_view /*name*/, std::string_view /*text*/) {}

 private:
  double scale_;
};

/// `config` with its scene-pixel keys multiplied by scale^size_power (SizeScaler).
template <class C>
C scale_sizes(C config, double scale) {
  SizeScaler scaler(scale);
  describe(scaler, config);
  return config;
}

}  // namespace egotrack::config_walk
