#pragma once
/// @file config.hpp
/// The configuration file: the pipeline's settings (TrackerConfig) plus the renderer's and
/// the scoring's, read and written as YAML.
///
/// Each stage owns its settings (`<stage>/config.hpp`: the struct, its documented defaults
/// and the description of its keys). Everything here walks those descriptions, so a key
/// exists once, in its stage: the dump, the reader, single-key overrides (`--set`), the key
/// list and the docs table (docs/configuration.md) all follow it. Stages never include this
/// header; the Tracker, the Python module, the ROS node and the program do.
///
/// Dotted keys are member paths ("filter.n_max" is Config::filter.n_max); enums are written by
/// their names (core/enum_names.hpp). File shape (every key optional; absent keys keep the
/// base value):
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

#include "egotrack/core/config_keys.hpp"
#include "egotrack/evaluation/config.hpp"
#include "egotrack/tracker.hpp"
#include "egotrack/video/config.hpp"

namespace egotrack {

/// Everything a configuration file sets. Derives from TrackerConfig, so it can be handed to
/// the Tracker as is.
struct Config : TrackerConfig {
  using Base = TrackerConfig;
  RenderConfig render;    ///< render.*: the overlay video.
  EvaluationConfig eval;  ///< eval.*: scoring against ground truth.
};

template <class Keys>
void describe(Keys& k, Config& c) {
  describe(k, static_cast<TrackerConfig&>(c));
  k.section(c.render, "render", "Overlay video / PNG renderer; sizes are output pixels.");
  k.section(c.eval, "eval", "Scoring against ground truth (docs/evaluation.md has every definition).");
}

/// Throws ConfigError naming the first bad key (its full key, as the file writes it).
void validate(const Config& config);

/// Every leaf key, in dump order. Invariant: each field of Config appears exactly once.
[[nodiscard]] const std::vector<ConfigKey>& config_keys();
/// Every section, root ("") first, in dump order.
[[nodiscard]] const std::vector<ConfigSection>& config_sections();

/// The configuration as commented YAML: nested maps, a comment line per key with its doc.
/// Post: parse_config_yaml(dump_config_yaml(c), ...) reproduces c exactly (doubles are written
/// in their shortest round-trip form).
[[nodiscard]] std::string dump_config_yaml(const Config& config);

/// A Markdown table "| Key | Default | Meaning |" of every key, values taken from `config`
/// (docs/configuration.md holds it for the defaults; a test checks it is current).
[[nodiscard]] std::string dump_config_markdown(const Config& config = {});

/// Applies YAML `text` over `base` and validates the result. `source` names the text in
/// messages (a file name; may be empty). Throws ConfigError "<source>:<line>: unknown key
/// 'filter.n_maxx'" (with a suggestion when one is close), "<source>:<line>: filter.n_min
/// must be an integer, got 'many'", or validate()'s message with the source and the line that
/// set the key. Throws InputError when the text is not YAML or its top level is not a map.
[[nodiscard]] Config parse_config_yaml(std::string_view text, std::string_view source, Config base = {});

/// Reads a YAML file and applies it over `base` as parse_config_yaml does. Throws InputError
/// naming the file when it cannot be read.
[[nodiscard]] Config load_config(const std::filesystem::path& file, Config base = {});

/// The value of one key as the dump writes it (e.g. "two-pass", "0.05", "[1, 2]").
/// Throws ConfigError for an unknown key.
[[nodiscard]] std::string get_config_value(const Config& config, std::string_view key);

/// Sets one key from YAML text (e.g. set_config_value(c, "filter.n_max", "8000")). Does not
/// validate (callers validate once after all changes). Throws ConfigError naming the key when
/// it is unknown or the value has the wrong type.
void set_config_value(Config& config, std::string_view key, std::string_view value);

/// Defaults, `file` over them (when not empty), then each "KEY=VALUE" override in order;
/// validated. What the program's --config FILE and --set options give. Throws as above.
[[nodiscard]] Config load_effective_config(const std::filesystem::path& file,
                                           const std::vector<std::string>& overrides = {});

}  // namespace egotrack
