#include "cli_common.hpp"

#include <cstdio>
#include <cstdlib>
#include <string_view>

#include <fmt/format.h>
#include <yaml-cpp/yaml.h>

#include "egotrack/core/error.hpp"

namespace egotrack::cli {

cv::Size parse_size(const std::string& text, const std::string& option) {
  int w = 0, h = 0;
  char x = 0, extra = 0;
  if (std::sscanf(text.c_str(), "%d%c%d%c", &w, &x, &h, &extra) != 3 || (x != 'x' && x != 'X') || w < 16 || h < 16 ||
      w > 16384 || h > 16384) {
    throw ConfigError(fmt::format("{} ({}) must be WIDTHxHEIGHT, e.g. 320x240", option, text));
  }
  return {w, h};
}

FrameSequenceOptions SequenceOptions::frame_options(bool force_strict) const {
  FrameSequenceOptions f;
  if (stride < 1) throw ConfigError(fmt::format("--stride ({}) must be at least 1", stride));
  if (first < 1) throw ConfigError(fmt::format("--first ({}) must be at least 1", first));
  if (last != 0 && last < first) throw ConfigError(fmt::format("--last ({}) must not be before --first ({})", last, first));
  f.stride = stride;
  f.first = first;
  f.last = last;
  if (!resize.empty()) f.resize = parse_size(resize, "--resize");
  if (!fps.empty()) {
    char* end = nullptr;
    const double v = std::strtod(fps.c_str(), &end);
    if (end == fps.c_str() || *end != '\0' || !(v > 0.0 && v < 1000.0))
      throw ConfigError(fmt::format("--fps ({}) must be a frame rate in (0, 1000) frames per second", fps));
    f.fps = v;
  }
  f.strict = strict || force_strict;
  return f;
}

FrameSequenceOptions SequenceOptions::frame_options(const TrackerConfig& config, bool force_strict) const {
  FrameSequenceOptions f = frame_options(force_strict);
  f.max_width = config.working_width;  // --resize, when given, wins (FrameSequence)
  return f;
}

void add_sequence_options(CLI::App& cmd, SequenceOptions& o) {
  cmd.add_option("--stride", o.stride, "Use every Nth frame (PARSE-27k: 15)")->capture_default_str();
  cmd.add_option("--first", o.first, "First frame to use (1-based position in the input)")->capture_default_str();
  cmd.add_option("--last", o.last, "Last frame to use (0 = to the end)")->capture_default_str();
  cmd.add_option("--resize", o.resize, "Resize frames to WxH before processing (overrides working_width)");
  cmd.add_option("--fps", o.fps,
                 "Frame rate, frames per second, over the input's own (a video's metadata, seqinfo.ini; else 30): "
                 "time stamps and the video written");
  cmd.add_flag("--strict", o.strict, "An unreadable frame is an error (default: skipped with a warning)");
}

Config ConfigOptions::load() const { return load_effective_config(config_file, sets); }

void add_config_options(CLI::App& cmd, ConfigOptions& o, const std::string& example) {
  cmd.add_option("--config", o.config_file, "YAML configuration (see 'egotrack config --dump')");
  cmd.add_option("--set", o.sets, fmt::format("Override one configuration key, e.g. --set {} (repeatable)", example));
}

void add_tracker_options(CLI::App& cmd, TrackerOverrides& o) {
  add_config_options(cmd, o);
  const TrackerConfig defaults;
  cmd.add_option("--estimator", o.estimator,
                 fmt::format("Ego-motion estimator: {} (default {})", enum_choices<EstimatorKind>(),
                             to_string(defaults.ego.kind)));
  cmd.add_option("--model", o.model,
                 fmt::format("Warp model: {} (default {})", enum_choices<WarpModelKind>(), to_string(defaults.ego.model)));
  cmd.add_option("--features", o.features,
                 fmt::format("Correspondences: {} (default {})", enum_choices<FeatureKind>(),
                             to_string(defaults.ego.features.kind)));
  cmd.add_option("--particles", o.particles, "Particle count bounds MIN:MAX for KLD-sampling (default 500:5000)");
  cmd.add_option("--seed", o.seed, "Random seed of the particle filter (default 1)");
  cmd.add_option("--threads", o.threads, "Worker threads (0 = all cores); results do not depend on it");
}

void add_key_option(CLI::App& cmd, TrackerOverrides& o, const std::string& flag, const std::string& key,
                    const std::string& help) {
  cmd.add_option_function<std::string>(
      flag, [&o, flag, key](const std::string& text) { o.keyed.push_back({flag, key, text}); }, help);
}

Config TrackerOverrides::apply() const {
  // Each flag names its key; the flags go after --set, as items of the same codec.
  std::vector<std::pair<std::string, std::string>> flags;  // "--seed (filter.seed)", KEY=VALUE
  const auto flag = [&](const char* name, const char* key, const std::string& text) {
    if (!text.empty()) flags.emplace_back(fmt::format("{} ({})", name, key), fmt::format("{}={}", key, text));
  };
  flag("--estimator", "ego.kind", estimator);
  flag("--model", "ego.model", model);
  flag("--features", "ego.features.kind", features);
  if (!particles.empty()) {
    const auto colon = particles.find(':');
    if (colon == std::string::npos || colon == 0 || colon + 1 == particles.size()) {
      throw ConfigError(fmt::format("--particles ({}) must be MIN:MAX, e.g. 500:5000", particles));
    }
    flag("--particles", "filter.n_min", particles.substr(0, colon));
    flag("--particles", "filter.n_max", particles.substr(colon + 1));
  }
  flag("--seed", "filter.seed", seed);
  flag("--threads", "threads", threads);
  for (const auto& k : keyed) flag(k.flag.c_str(), k.key.c_str(), k.text);
  std::vector<std::string> items = sets;
  for (const auto& f : flags) items.push_back(f.second);
  try {
    return load_effective_config(config_file, items);
  } catch (const ConfigError& e) {
    // Name the flag when one of them set the bad key.
    for (const auto& [name, item] : flags) {
      if (item.rfind(e.key() + "=", 0) != 0) continue;
      std::string_view what = e.what();
      if (what.rfind("--set: ", 0) == 0) what.remove_prefix(7);  // the flag, not --set, gave it
      throw ConfigError(fmt::format("{}: {}", name, what), e.key());
    }
    throw;
  }
}

std::string sequence_name(const std::filesystem::path& input) {
  auto p = input;
  if (p.filename().empty()) p = p.parent_path();  // "data/sample/"
  if (std::filesystem::is_directory(p)) {
    const auto name = std::filesystem::weakly_canonical(p).filename().string();
    return name.empty() ? "sequence" : name;
  }
  return p.stem().string();
}

namespace {
nlohmann::json yaml_to_json(const YAML::Node& node) {
  switch (node.Type()) {
    case YAML::NodeType::Map: {
      nlohmann::json out = nlohmann::json::object();
      for (const auto& kv : node) out[kv.first.as<std::string>()] = yaml_to_json(kv.second);
      return out;
    }
    case YAML::NodeType::Sequence: {
      nlohmann::json out = nlohmann::json::array();
      for (const auto& v : node) out.push_back(yaml_to_json(v));
      return out;
    }
    case YAML::NodeType::Scalar: {
      const auto s = node.as<std::string>();
      if (s == "true" || s == "false") return s == "true";
      try {
        std::size_t used = 0;
        const long long i = std::stoll(s, &used);
        if (used == s.size()) return i;
        const double d = std::stod(s, &used);
        if (used == s.size()) return d;
      } catch (const std::exception&) {
      }
      return s;
    }
    default: return nullptr;
  }
}
}  // namespace

nlohmann::json config_to_json(const Config& config) { return yaml_to_json(YAML::Load(dump_config_yaml(config))); }

}  // namespace egotrack::cli
