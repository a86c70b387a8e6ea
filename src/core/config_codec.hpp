#pragma once
// The configuration file codec, for any root config type whose describe() lists its stages'
// sections (egotrack/config.hpp instantiates it for Config): YAML in and out, single keys
// (--set), the Markdown key table of docs/configuration.md, and the list of keys. It only
// walks the stages' descriptions, so a key added to a stage reaches all of these unchanged.

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <set>
#include <sstream>
#include <stdexcept>
#include <string>
#include <string_view>
#include <type_traits>
#include <vector>

#include <fmt/format.h>
#include <yaml-cpp/yaml.h>

#include "core/config_walk.hpp"
#include "egotrack/core/config_keys.hpp"
#include "egotrack/core/enum_names.hpp"
#include "egotrack/core/error.hpp"

namespace egotrack::config_codec {

using config_walk::join_key;

// ---------------------------------------------------------------------------------------------
// Scalar text <-> value, strictly: "12abc" is not an integer, "2.5" is not an int.

inline std::string_view strip_plus(std::string_view s) { return (!s.empty() && s.front() == '+') ? s.substr(1) : s; }

inline std::string lower(std::string_view s) {
  std::string out(s);
  std::transform(out.begin(), out.end(), out.begin(), [](unsigned char ch) { return static_cast<char>(std::tolower(ch)); });
  return out;
}

template <class I>
std::optional<I> parse_integer(std::string_view s) {
  s = strip_plus(s);
  I value{};
  const auto [ptr, ec] = std::from_chars(s.data(), s.data() + s.size(), value);
  if (s.empty() || ec != std::errc{} || ptr != s.data() + s.size()) return std::nullopt;
  return value;
}

inline std::optional<double> parse_number(std::string_view text) {
  const std::string s = lower(text);
  if (s == ".inf" || s == "+.inf") return HUGE_VAL;
  if (s == "-.inf") return -HUGE_VAL;
  if (s == ".nan") return std::nan("");
  const std::string_view v = strip_plus(s);
  double value = 0.0;
  const auto [ptr, ec] = std::from_chars(v.data(), v.data() + v.size(), value);
  if (v.empty() || ec != std::errc{} || ptr != v.data() + v.size()) return std::nullopt;
  return value;
}

// Shortest text that reads back to the same double; always with a '.' so that YAML 1.1
// readers (PyYAML) also take it for a float.
inline std::string dump_number(double v) {
  if (std::isnan(v)) return ".nan";
  if (std::isinf(v)) return v > 0 ? ".inf" : "-.inf";
  std::string s = fmt::format("{}", v);
  if (s.find_first_of(".") == std::string::npos) {
    const auto e = s.find_first_of("eE");
    s.insert(e == std::string::npos ? s.size() : e, ".0");
  }
  return s;
}

inline std::string quote(std::string_view s) {
  std::string out = "\"";
  for (const char ch : s) {
    switch (ch) {
      case '"': out += "\\\""; break;
      case '\\': out += "\\\\"; break;
      case '\n': out += "\\n"; break;
      case '\t': out += "\\t"; break;
      default:
        if (static_cast<unsigned char>(ch) < 0x20) {
          out += fmt::format("\\x{:02x}", static_cast<unsigned char>(ch));
        } else {
          out += ch;
        }
    }
  }
  return out + "\"";
}

// A ValueCodec<T> knows how a value of type T is written and read: kind, expected (for
// messages), dump(v), parse(node) -> optional (nullopt = wrong type), choices().
template <class T>
struct ValueCodec;

template <class I, ValueKind K>
struct IntegerCodec {
  static constexpr ValueKind kind = K;
  static constexpr std::string_view expected = K == ValueKind::Unsigned ? "a non-negative integer" : "an integer";
  static std::string dump(I v) { return fmt::format("{}", v); }
  static std::optional<I> parse(const YAML::Node& n) { return n.IsScalar() ? parse_integer<I>(n.Scalar()) : std::nullopt; }
  static std::vector<std::string> choices() { return {}; }
};
template <>
struct ValueCodec<int> : IntegerCodec<int, ValueKind::Integer> {};
template <>
struct ValueCodec<unsigned> : IntegerCodec<unsigned, ValueKind::Unsigned> {};

template <>
struct ValueCodec<double> {
  static constexpr ValueKind kind = ValueKind::Number;
  static constexpr std::string_view expected = "a number";
  static std::string dump(double v) { return dump_number(v); }
  static std::optional<double> parse(const YAML::Node& n) { return n.IsScalar() ? parse_number(n.Scalar()) : std::nullopt; }
  static std::vector<std::string> choices() { return {}; }
};

template <>
struct ValueCodec<bool> {
  static constexpr ValueKind kind = ValueKind::Boolean;
  static constexpr std::string_view expected = "true or false";
  static std::string dump(bool v) { return v ? "true" : "false"; }
  static std::optional<bool> parse(const YAML::Node& n) {
    if (!n.IsScalar()) return std::nullopt;
    const std::string s = lower(n.Scalar());
    if (s == "true" || s == "yes" || s == "on") return true;
    if (s == "false" || s == "no" || s == "off") return false;
    return std::nullopt;
  }
  static std::vector<std::string> choices() { return {}; }
};

template <>
struct ValueCodec<std::string> {
  static constexpr ValueKind kind = ValueKind::Text;
  static constexpr std::string_view expected = "a string";
  static std::string dump(const std::string& v) { return quote(v); }
  static std::optional<std::string> parse(const YAML::Node& n) {
    return n.IsScalar() ? std::optional<std::string>(n.Scalar()) : std::nullopt;
  }
  static std::vector<std::string> choices() { return {}; }
};

template <>
struct ValueCodec<std::vector<int>> {
  static constexpr ValueKind kind = ValueKind::IntegerList;
  static constexpr std::string_view expected = "a list of integers, e.g. [1, 2]";
  static std::string dump(const std::vector<int>& v) { return fmt::format("[{}]", fmt::join(v, ", ")); }
  static std::optional<std::vector<int>> parse(const YAML::Node& n) {
    if (!n.IsSequence()) return std::nullopt;
    std::vector<int> out;
    for (const auto& item : n) {
      auto v = ValueCodec<int>::parse(item);
      if (!v) return std::nullopt;
      out.push_back(*v);
    }
    return out;
  }
  static std::vector<std::string> choices() { return {}; }
};

// Enums go by their names (core/enum_names.hpp), the list every other use reads too.
template <NamedEnum E>
struct ValueCodec<E> {
  static constexpr ValueKind kind = ValueKind::Choice;
  static constexpr std::string_view expected = "one of the names listed for it";
  static std::string dump(E v) { return std::string(to_string(v)); }
  static std::optional<E> parse(const YAML::Node& n) {
    return n.IsScalar() ? enum_from_string<E>(n.Scalar()) : std::nullopt;
  }
  static std::vector<std::string> choices() {
    std::vector<std::string> out;
    for (const auto& [e, name] : EnumNames<E>::names) out.emplace_back(name);
    return out;
  }
};

// ---------------------------------------------------------------------------------------------
// Messages.

inline std::size_t edit_distance(std::string_view a, std::string_view b) {
  std::vector<std::size_t> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diagonal = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t up = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diagonal + (a[i - 1] == b[j - 1] ? 0 : 1)});
      diagonal = up;
    }
  }
  return row[b.size()];
}

inline std::string describe_node(const YAML::Node& n) {
  if (n.IsMap()) return "a map";
  if (n.IsSequence()) return "a list";
  if (n.IsNull()) return "no value";
  return fmt::format("'{}'", n.Scalar());
}

// "file:line: " (or "file: " or "") for messages.
inline std::string where(std::string_view source, int line) {
  if (source.empty()) return {};
  if (line <= 0) return fmt::format("{}: ", source);
  return fmt::format("{}:{}: ", source, line);
}

inline int line_of(const YAML::Node& n) {
  const YAML::Mark m = n.Mark();
  return m.is_null() ? 0 : m.line + 1;
}

// The key's documentation with its accepted names or range, as the dump and the docs show it.
inline std::string full_doc(const ConfigKey& k) {
  std::string doc = k.doc;
  if (!k.choices.empty()) doc += fmt::format(" One of: {}.", fmt::join(k.choices, ", "));
  if (!k.bounds.empty()) doc += fmt::format(" Must {}.", k.bounds);
  if (k.size_power == 1) doc += " Scales with the working width (pixel_scale_width).";
  if (k.size_power == 2) doc += " Scales with the working width squared (pixel_scale_width).";
  return doc;
}

// ---------------------------------------------------------------------------------------------
// The codec of one root type.

template <class Root>
class Codec {
 public:
  /// The codec of Root, its key list built once from Root's description.
  static const Codec& instance() {
    static const Codec codec;
    return codec;
  }

  [[nodiscard]] const std::vector<ConfigKey>& keys() const { return keys_; }
  [[nodiscard]] const std::vector<ConfigSection>& sections() const { return sections_; }

  [[nodiscard]] std::string dump_yaml(const Root& config) const {
    const std::vector<std::string> values = dumped_values(config);
    std::string out =
        "# egotrack configuration. Every key is optional: a key left out keeps its default.\n"
        "# Use it with 'egotrack track INPUT --config FILE'; check it with 'egotrack config --check FILE'.\n";
    std::vector<std::string> open;  // path of the section being written
    std::set<std::string> closed;
    for (std::size_t i = 0; i < keys_.size(); ++i) {
      const ConfigKey& k = keys_[i];
      const std::vector<std::string> parts = split_key(k.key);
      std::size_t common = 0;
      while (common < open.size() && common + 1 < parts.size() && open[common] == parts[common]) ++common;
      while (open.size() > common) {
        closed.insert(join_parts(open, open.size()));
        open.pop_back();
      }
      while (open.size() + 1 < parts.size()) {
        open.push_back(parts[open.size()]);
        const std::string path = join_parts(open, open.size());
        // A section split in two would be written as two maps with the same name.
        if (closed.count(path) != 0) throw std::logic_error("config description: the keys of '" + path + "' are not together");
        const std::string indent(2 * (open.size() - 1), ' ');
        if (open.size() == 1) out += "\n";
        if (const ConfigSection* s = find_section(path)) out += indent + "# " + s->doc + "\n";
        out += indent + open.back() + ":\n";
      }
      const std::string indent(2 * open.size(), ' ');
      if (open.empty()) out += "\n";
      out += indent + "# " + full_doc(k) + "\n";
      out += indent + parts.back() + ": " + values[i] + "\n";
    }
    return out;
  }

  [[nodiscard]] std::string dump_markdown(const Root& config) const {
    auto cell = [](const std::string& s) {
      std::string out;
      for (const char ch : s) {
        if (ch == '|') out += '\\';
        out += ch;
      }
      return out;
    };
    const std::vector<std::string> values = dumped_values(config);
    std::string out = "| Key | Default | Meaning |\n|---|---|---|\n";
    std::string section;
    for (std::size_t i = 0; i < keys_.size(); ++i) {
      const ConfigKey& k = keys_[i];
      const auto dot = k.key.rfind('.');
      const std::string parent = dot == std::string::npos ? std::string{} : k.key.substr(0, dot);
      if (parent != section) {
        section = parent;
        if (const ConfigSection* s = find_section(parent); s != nullptr && !parent.empty()) {
          out += fmt::format("| **`{}`** | | *{}* |\n", parent, cell(s->doc));
        }
      }
      out += fmt::format("| `{}` | `{}` | {} |\n", k.key, cell(values[i]), cell(full_doc(k)));
    }
    return out;
  }

  [[nodiscard]] Root parse_yaml(std::string_view text, std::string_view source, Root base) const {
    YAML::Node root;
    try {
      root = YAML::Load(std::string(text));
    } catch (const YAML::Exception& e) {
      const int line = e.mark.is_null() ? 0 : e.mark.line + 1;
      throw InputError(fmt::format("{}not valid YAML: {}", where(source.empty() ? "config" : source, line), e.msg));
    }
    LoadState state{source, {}};
    if (root.IsMap()) {
      load_map(base, "", root, state);
    } else if (!root.IsNull()) {
      throw InputError(fmt::format("{}a config file must be a map of keys, got {}",
                                   where(source.empty() ? "config" : source, line_of(root)), describe_node(root)));
    }
    check(base, state);
    return base;
  }

  [[nodiscard]] Root load_file(const std::filesystem::path& file, Root base) const {
    std::error_code ec;
    if (!std::filesystem::is_regular_file(file, ec)) {
      throw InputError(fmt::format("{}: cannot read config file: {}", file.string(),
                                   std::filesystem::exists(file, ec) ? "not a regular file" : "no such file"));
    }
    std::ifstream in(file, std::ios::binary);
    std::ostringstream text;
    text << in.rdbuf();
    if (!in) throw InputError(fmt::format("{}: cannot read config file", file.string()));
    return parse_yaml(text.str(), file.string(), std::move(base));
  }

  [[nodiscard]] std::string get(const Root& config, std::string_view key) const {
    if (find_key(key) == nullptr) throw ConfigError(fmt::format("unknown key '{}'{}", key, suggestion(key)), std::string(key));
    std::string out;
    Root copy = config;
    config_walk::walk_keys(
        copy, "",
        [&](const std::string& full, auto& field, std::string_view, const Bounds&) {
          if (full == key) out = ValueCodec<std::remove_cvref_t<decltype(field)>>::dump(field);
        },
        [](const std::string&, std::string_view, std::size_t) {});
    return out;
  }

  void set(Root& config, std::string_view key, std::string_view value) const {
    YAML::Node node;
    try {
      node = YAML::Load(std::string(value));
    } catch (const YAML::Exception& e) {
      throw ConfigError(fmt::format("{}: value '{}' is not valid YAML: {}", key, value, e.msg), std::string(key));
    }
    LoadState state{};
    load_value(config, std::string(key), node, 0, state);
  }

  [[nodiscard]] Root effective(const std::filesystem::path& file, const std::vector<std::string>& overrides) const {
    Root config = file.empty() ? Root{} : load_file(file, Root{});
    if (overrides.empty()) return config;
    LoadState state{"--set", {}};
    for (const std::string& item : overrides) {
      const auto eq = item.find('=');
      if (eq == std::string::npos || eq == 0) {
        throw ConfigError(fmt::format("--set '{}': expected KEY=VALUE, e.g. filter.n_max=8000", item));
      }
      const std::string key = item.substr(0, eq);
      YAML::Node node;
      try {
        node = YAML::Load(item.substr(eq + 1));
      } catch (const YAML::Exception& e) {
        throw ConfigError(fmt::format("--set {}: value '{}' is not valid YAML: {}", key, item.substr(eq + 1), e.msg), key);
      }
      state.lines.erase(key);  // a later --set may repeat a key on purpose
      load_value(config, key, node, 0, state);
    }
    // The bad value may come from the file or from --set: name only the key.
    check(config, LoadState{});
    return config;
  }

  /// validate() of the whole root: every stage's bounds and rules, messages naming full keys.
  static void validate(const Root& config) {
    Root copy = config;
    config_walk::KeyChecker checker{""};
    describe(checker, copy);
  }

 private:
  struct KeyInfo {
    std::string expected;  // for "must be <expected>" messages
  };
  struct LoadState {
    std::string_view source;
    std::map<std::string, int, std::less<>> lines;  // key -> line where the file set it
  };

  Codec() {
    std::size_t root_fields = config_walk::field_count<Root>();
    if constexpr (requires { typename Root::Base; }) {
      root_fields += config_walk::field_count<typename Root::Base>() - 1;  // the base counts as one
    }
    sections_.push_back(ConfigSection{"", "egotrack configuration.", root_fields});
    Root defaults{};
    config_walk::walk_keys(
        defaults, "",
        [&](const std::string& full, auto& field, std::string_view doc, const Bounds& bounds) {
          using T = std::remove_cvref_t<decltype(field)>;
          using C = ValueCodec<T>;
          ConfigKey k{full, std::string(doc), C::kind, C::choices(), {}, 0};
          if constexpr (config_walk::is_number<T>) {
            if (std::isfinite(bounds.lo) || std::isfinite(bounds.hi) || bounds.odd_only) k.bounds = bounds.rule();
            k.size_power = bounds.size_power;
          }
          std::string expected(C::expected);
          if (!k.choices.empty()) expected = fmt::format("one of {}", fmt::join(k.choices, ", "));
          if (!key_index_.emplace(full, keys_.size()).second) {
            throw std::logic_error("config description: key '" + full + "' listed twice");
          }
          keys_.push_back(std::move(k));
          infos_.push_back(KeyInfo{std::move(expected)});
        },
        [&](const std::string& full, std::string_view doc, std::size_t fields) {
          section_index_.emplace(full, sections_.size());
          sections_.push_back(ConfigSection{full, std::string(doc), fields});
        });
  }

  [[nodiscard]] const ConfigKey* find_key(std::string_view key) const {
    auto it = key_index_.find(key);
    return it == key_index_.end() ? nullptr : &keys_[it->second];
  }
  [[nodiscard]] const ConfigSection* find_section(std::string_view key) const {
    if (key.empty()) return &sections_.front();
    auto it = section_index_.find(key);
    return it == section_index_.end() ? nullptr : &sections_[it->second];
  }

  // Every key's value as the dump writes it, in key order.
  [[nodiscard]] std::vector<std::string> dumped_values(const Root& config) const {
    std::vector<std::string> values;
    values.reserve(keys_.size());
    Root copy = config;
    config_walk::walk_keys(
        copy, "",
        [&](const std::string&, auto& field, std::string_view, const Bounds&) {
          values.push_back(ValueCodec<std::remove_cvref_t<decltype(field)>>::dump(field));
        },
        [](const std::string&, std::string_view, std::size_t) {});
    return values;
  }

  // " (did you mean 'filter.n_max'?)" when a known key or section is close, else "".
  [[nodiscard]] std::string suggestion(std::string_view key) const {
    std::string best;
    std::size_t best_distance = 3;  // at most two edits away
    auto consider = [&](const std::string& candidate) {
      if (candidate.empty()) return;
      const std::size_t d = edit_distance(key, candidate);
      if (d < best_distance) {
        best_distance = d;
        best = candidate;
      }
    };
    for (const auto& k : keys_) consider(k.key);
    for (const auto& s : sections_) consider(s.key);
    return best.empty() ? std::string{} : fmt::format(" (did you mean '{}'?)", best);
  }

  void load_map(Root& config, const std::string& prefix, const YAML::Node& map, LoadState& state) const {
    for (const auto& kv : map) {
      const YAML::Node& name = kv.first;
      const int line = line_of(name);
      if (!name.IsScalar()) {
        throw ConfigError(fmt::format("{}keys must be plain names, got {}", where(state.source, line), describe_node(name)));
      }
      load_value(config, join_key(prefix, name.Scalar()), kv.second, line, state);
    }
  }

  void load_value(Root& config, const std::string& key, const YAML::Node& value, int line, LoadState& state) const {
    if (auto it = state.lines.find(key); it != state.lines.end()) {
      throw ConfigError(
          fmt::format("{}key '{}' given twice (first on line {})", where(state.source, line), key, it->second), key);
    }
    if (auto it = key_index_.find(key); it != key_index_.end()) {
      bool parsed = false;
      config_walk::walk_keys(
          config, "",
          [&](const std::string& full, auto& field, std::string_view, const Bounds&) {
            if (full != key) return;
            auto v = ValueCodec<std::remove_cvref_t<decltype(field)>>::parse(value);
            if (v) field = std::move(*v);
            parsed = v.has_value();
          },
          [](const std::string&, std::string_view, std::size_t) {});
      if (!parsed) {
        throw ConfigError(fmt::format("{}{} must be {}, got {}", where(state.source, line), key,
                                      infos_[it->second].expected, describe_node(value)),
                          key);
      }
      state.lines.emplace(key, line);
      return;
    }
    if (find_section(key) != nullptr && !key.empty()) {
      if (value.IsNull()) return;  // an empty section (all its keys commented out)
      if (!value.IsMap()) {
        throw ConfigError(
            fmt::format("{}{} must be a map of keys, got {}", where(state.source, line), key, describe_node(value)), key);
      }
      load_map(config, key, value, state);
      return;
    }
    throw ConfigError(fmt::format("{}unknown key '{}'{}", where(state.source, line), key, suggestion(key)), key);
  }

  // Validates, and prefixes the message with the file and the line that set the key.
  static void check(const Root& config, const LoadState& state) {
    try {
      validate(config);
    } catch (const ConfigError& e) {
      int line = 0;
      if (auto it = state.lines.find(e.key()); it != state.lines.end()) line = it->second;
      throw ConfigError(where(state.source, line) + e.what(), e.key());
    }
  }

  static std::vector<std::string> split_key(std::string_view key) {
    std::vector<std::string> parts;
    std::size_t start = 0;
    while (true) {
      const std::size_t dot = key.find('.', start);
      parts.emplace_back(key.substr(start, dot == std::string_view::npos ? std::string_view::npos : dot - start));
      if (dot == std::string_view::npos) return parts;
      start = dot + 1;
    }
  }

  static std::string join_parts(const std::vector<std::string>& parts, std::size_t count) {
    std::string out;
    for (std::size_t i = 0; i < count; ++i) out += (i ? "." : "") + parts[i];
    return out;
  }

  std::vector<ConfigKey> keys_;
  std::vector<KeyInfo> infos_;
  std::vector<ConfigSection> sections_;  // root first
  std::map<std::string, std::size_t, std::less<>> key_index_;
  std::map<std::string, std::size_t, std::less<>> section_index_;
};

}  // namespace egotrack::config_codec
