#include "cli_common.hpp"

#include <cstdio>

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

Config TrackerOverrides::apply() const {
  Config c = load();
  if (!estimator.empty()) c.ego.kind = parse_enum<EstimatorKind>(estimator);
  if (!model.empty()) c.ego.model = parse_enum<WarpModelKind>(model);
  if (!features.empty()) c.ego.features.kind = parse_enum<FeatureKind>(features);
  if (!particles.empty()) {
    int lo = 0, hi = 0;
    char colon = 0, extra = 0;
    if (std::sscanf(particles.c_str(), "%d%c%d%c", &lo, &colon, &hi, &extra) != 3 || colon != ':') {
      throw ConfigError(fmt::format("--particles ({}) must be MIN:MAX, e.g. 500:5000", particles));
    }
    c.filter.n_min = lo;
    c.filter.n_max = hi;
  }
  if (seed >= 0) c.filter.seed = static_cast<unsigned>(seed);
  if (threads >= 0) c.threads = threads;
  validate(c);
  return c;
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
