#pragma once
// Options shared by the commands that run the pipeline (track, bench, detect): which frames to
// read, and the tracker configuration (a config file, then command-line overrides).

#include <filesystem>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "egotrack/config.hpp"
#include "egotrack/io/frame_sequence.hpp"

namespace egotrack::cli {

namespace fs = std::filesystem;
using json = nlohmann::json;

/// --stride, --first, --last, --resize, --strict.
struct SequenceOptions {
  int stride = 1;
  int first = 1;
  int last = 0;
  std::string resize;  ///< "WxH" or empty.
  std::string fps;     ///< --fps: frames per second, or empty (the input's own, else 30).
  bool strict = false;  ///< An unreadable frame is an error.
  /// The reading options; `force_strict` for commands that never skip a frame.
  [[nodiscard]] FrameSequenceOptions frame_options(bool force_strict = false) const;
  /// As above, with the pipeline's working size (working_width) unless --resize is given.
  [[nodiscard]] FrameSequenceOptions frame_options(const TrackerConfig& config, bool force_strict = false) const;
};
void add_sequence_options(CLI::App& cmd, SequenceOptions& o);

/// --config FILE and --set KEY=VALUE: the configuration file and single keys over it.
struct ConfigOptions {
  std::string config_file;
  std::vector<std::string> sets;  ///< --set KEY=VALUE, applied after the file.
  /// Defaults, the file over them, then the --set keys; validated.
  [[nodiscard]] Config load() const;
};
/// Registers --config and --set; `example` is the --set example in the help ("filter.n_max=8000").
void add_config_options(CLI::App& cmd, ConfigOptions& o, const std::string& example = "filter.n_max=8000");

/// --config and --set, then --estimator, --model, --features, --particles, --seed, --threads.
/// Each flag given becomes a KEY=VALUE item after the --set ones, so a flag is parsed and
/// bounded exactly as its key is ("--seed -5" fails as "--set filter.seed=-5" does).
struct TrackerOverrides : ConfigOptions {
  std::string estimator, model, features, particles, seed, threads;
  /// A flag of one command that sets one key (detect's --threshold), with the text given.
  struct KeyedFlag {
    std::string flag, key, text;
  };
  std::vector<KeyedFlag> keyed;
  /// The effective configuration: defaults, the config file over them, then the flags given.
  /// Throws ConfigError naming the option and its key.
  [[nodiscard]] Config apply() const;
};
/// Registers an option that sets `key` (e.g. detect's --threshold for detection.threshold):
/// its text goes through the same parsing and bounds as --set KEY=VALUE.
void add_key_option(CLI::App& cmd, TrackerOverrides& o, const std::string& flag, const std::string& key,
                    const std::string& help);
void add_tracker_options(CLI::App& cmd, TrackerOverrides& o);

/// Parses "WxH" (e.g. "320x240"); ConfigError naming `option` otherwise.
cv::Size parse_size(const std::string& text, const std::string& option);
/// The name of a sequence for output folders: the folder name, or the video's stem.
std::string sequence_name(const std::filesystem::path& input);
/// The configuration as JSON (the same keys as the YAML config file).
nlohmann::json config_to_json(const Config& config);

}  // namespace egotrack::cli
