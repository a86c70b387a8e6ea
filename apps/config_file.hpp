#pragma once
/// @file config_file.hpp
/// YAML configuration files: egotrack::TrackerConfig plus DetectionConfig, RenderConfig and
/// EvaluationConfig (AppConfig below).
///
/// One table of (dotted key, field, doc) entries (apps/config_file.cpp) drives everything
/// here: the dump, the loader, single-key overrides and the documentation table, so a field
/// cannot be dumped but not loaded. Dotted keys are the member paths of AppConfig
/// ("filter.n_max" is AppConfig::filter.n_max, "render.panels" AppConfig::render.panels);
/// enums are written by their command-line names (to_string / parse_* of config.hpp and
/// types.hpp).
///
/// File shape (every key optional; absent keys keep the base value):
///
///     ego:
///       kind: two-pass
///       features: {kind: klt, max_features: 300}
///     filter:
///       n_max: 8000
///     threads: 2
///     render: {panels: true}
///     eval: {iou: 0.5}

#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "egotrack/config.hpp"

namespace egotrack::cli {

/// Everything a config file sets: the tracker's configuration (top-level keys: ego,
/// compensation, filter, cluster, tracks, threads), the threshold detector's (detection.*),
/// the renderer's (render.*), the scoring's (eval.*) and the stereo path's (stereo.*). Derives from TrackerConfig so it
/// can be handed to the Tracker as is.
struct AppConfig : TrackerConfig {
  DetectionConfig detection;
  RenderConfig render;
  EvaluationConfig eval;
  StereoConfig stereo;  ///< stereo.*: seed 002's residual-flow path (track --right).
};

/// Validates every part (egotrack::validate of each); throws ConfigError naming the key.
void validate(const AppConfig& config);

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

/// One leaf key of the configuration.
struct ConfigKey {
  std::string key;                   ///< Dotted path, e.g. "filter.n_max".
  std::string doc;                   ///< One line: what the value means.
  ValueKind kind = ValueKind::Integer;
  std::vector<std::string> choices;  ///< The accepted names when kind == Choice, else empty.
};

/// One nested map of the configuration (a struct inside AppConfig).
struct ConfigSection {
  std::string key;         ///< Dotted path, e.g. "ego.features"; "" for the root.
  std::string doc;         ///< One line.
  std::size_t fields = 0;  ///< Data members of the struct (counted at compile time).
};

/// Every leaf key, in dump order. Invariant: each field of AppConfig appears exactly once.
[[nodiscard]] const std::vector<ConfigKey>& config_keys();
/// Every section, root ("") first, in dump order.
[[nodiscard]] const std::vector<ConfigSection>& config_sections();

/// The configuration as commented YAML: nested maps, a comment line per key with its doc.
/// Post: parse_config_yaml(dump_config_yaml(c), ...) reproduces c exactly (doubles are written
/// in their shortest round-trip form).
[[nodiscard]] std::string dump_config_yaml(const AppConfig& config);
/// As above, with detection.*, render.* and eval.* at their defaults.
[[nodiscard]] std::string dump_config_yaml(const TrackerConfig& config);

/// A Markdown table "| Key | Default | Meaning |" of every key, values taken from `config`
/// (docs/configuration.md holds it for the defaults; a test checks it is current).
[[nodiscard]] std::string dump_config_markdown(const AppConfig& config = {});

/// Applies YAML `text` over `base` and validates the result.
/// `source` names the text in messages (a file name; may be empty).
/// Throws ConfigError "<source>:<line>: unknown key 'filter.n_maxx'" (with a suggestion when
/// one is close), "<source>:<line>: filter.n_min must be an integer, got 'many'", or
/// validate()'s message naming the key, prefixed by the source and completed to the full key
/// ("features.klt_window" becomes "ego.features.klt_window"). Throws InputError when the text
/// is not YAML or its top level is not a map.
[[nodiscard]] AppConfig parse_config_yaml(std::string_view text, std::string_view source, AppConfig base = {});

/// Reads a YAML file and applies it over `base` as parse_config_yaml does.
/// Throws InputError naming the file when it cannot be read.
[[nodiscard]] AppConfig load_app_config(const std::filesystem::path& file, AppConfig base = {});

/// The TrackerConfig part of load_app_config(file) over `base` (detection.*, render.*, eval.*
/// are checked, then dropped).
[[nodiscard]] TrackerConfig load_config_yaml(const std::filesystem::path& file, TrackerConfig base = {});

/// The value of one key as the dump writes it (e.g. "two-pass", "0.05", "[1, 2]").
/// Throws ConfigError for an unknown key.
[[nodiscard]] std::string get_config_value(const AppConfig& config, std::string_view key);

/// Sets one key from YAML text (e.g. set_config_value(c, "filter.n_max", "8000")). Does not
/// validate (callers validate once after all changes). Throws ConfigError naming the key when
/// it is unknown or the value has the wrong type.
void set_config_value(AppConfig& config, std::string_view key, std::string_view value);

/// What a command's --config FILE and --set KEY=VALUE options give: defaults, FILE over them
/// (when not empty), then each override in order; validated. Throws as the functions above.
[[nodiscard]] AppConfig load_effective_config(const std::filesystem::path& file,
                                              const std::vector<std::string>& overrides = {});

}  // namespace egotrack::cli
