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

/// --stride, --first, --last, --resize.
struct SequenceOptions {
  int stride = 1;
  int first = 1;
  int last = 0;
  std::string resize;  ///< "WxH" or empty.
  [[nodiscard]] FrameSequenceOptions frame_options(bool strict = false) const;
};
void add_sequence_options(CLI::App& cmd, SequenceOptions& o);

/// --config, then --estimator, --model, --features, --particles, --seed, --threads on top.
struct TrackerOverrides {
  std::string config_file;
  std::vector<std::string> sets;  ///< --set KEY=VALUE, applied after the file.
  std::string estimator, model, features, particles;
  long long seed = -1;
  int threads = -1;
  /// The effective configuration: defaults, the config file over them, then the flags given.
  /// Throws ConfigError naming the option or key.
  [[nodiscard]] Config apply() const;
};
void add_tracker_options(CLI::App& cmd, TrackerOverrides& o);

/// Parses "WxH" (e.g. "320x240"); ConfigError naming `option` otherwise.
cv::Size parse_size(const std::string& text, const std::string& option);
/// The name of a sequence for output folders: the folder name, or the video's stem.
std::string sequence_name(const std::filesystem::path& input);
/// The configuration as JSON (the same keys as the YAML config file).
nlohmann::json config_to_json(const Config& config);

}  // namespace egotrack::cli
