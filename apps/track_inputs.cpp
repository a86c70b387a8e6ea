#include "track_inputs.hpp"

#include <algorithm>
#include <cstdio>
#include <fstream>
#include <map>

#include <fmt/format.h>

#include "egotrack/core/error.hpp"
#include "egotrack/io/frame_sequence.hpp"

namespace egotrack::cli {

using json = nlohmann::json;

Shard parse_shard(const std::string& text) {
  int i = -1, n = 0;
  char slash = 0, extra = 0;
  if (std::sscanf(text.c_str(), "%d%c%d%c", &i, &slash, &n, &extra) != 3 || slash != '/' || n < 1 || i < 0 || i >= n) {
    throw ConfigError(fmt::format("--shard ({}) must be I/N with 0 <= I < N, e.g. 0/4 (the first of 4 shares)", text));
  }
  return {i, n};
}

std::vector<DatasetSequence> select_shard(const std::vector<DatasetSequence>& all, Shard shard) {
  std::vector<DatasetSequence> out;
  for (std::size_t k = static_cast<std::size_t>(shard.index); k < all.size(); k += static_cast<std::size_t>(shard.count))
    out.push_back(all[k]);
  return out;
}

json combine_summaries(const std::string& input, json sequences) {
  std::stable_sort(sequences.begin(), sequences.end(), [](const json& a, const json& b) {
    return FrameSequence::natural_less(a.value("sequence", ""), b.value("sequence", ""));
  });
  long long frames = 0, dropped = 0;
  double seconds = 0;
  bool interrupted = false;
  for (const auto& s : sequences) {
    frames += s.value("frames", 0LL);
    seconds += s.value("seconds", 0.0);
    dropped += s.value("dropped", 0LL);
    interrupted = interrupted || s.value("interrupted", false);
  }
  json summary{{"input", input}, {"sequences", std::move(sequences)}};
  summary["frames"] = frames;
  summary["seconds"] = seconds;
  summary["fps"] = seconds > 0 ? static_cast<double>(frames) / seconds : 0.0;
  summary["dropped"] = dropped;
  summary["interrupted"] = interrupted;
  return summary;
}

json merge_summaries(const std::vector<std::filesystem::path>& files) {
  std::map<std::string, json> by_name;
  std::vector<std::string> inputs;
  for (const auto& file : files) {
    std::ifstream in(file);
    if (!in) throw InputError(fmt::format("{}: cannot open the summary", file.string()));
    json j;
    try {
      j = json::parse(in);
    } catch (const json::exception& e) {
      throw InputError(fmt::format("{}: not JSON ({})", file.string(), e.what()));
    }
    auto add = [&](const json& s) {
      if (!s.is_object() || !s.contains("sequence") || !s["sequence"].is_string())
        throw InputError(fmt::format("{}: a sequence summary without \"sequence\"", file.string()));
      by_name[s["sequence"].get<std::string>()] = s;
    };
    if (j.is_object() && j.contains("sequences") && j["sequences"].is_array()) {
      for (const auto& s : j["sequences"]) add(s);
      if (j.contains("input") && j["input"].is_string()) inputs.push_back(j["input"].get<std::string>());
    } else if (j.is_object() && j.contains("sequence")) {
      add(j);
    } else {
      throw InputError(fmt::format("{}: not an egotrack summary (no \"sequence\" or \"sequences\")", file.string()));
    }
  }
  json sequences = json::array();
  for (auto& [name, s] : by_name) sequences.push_back(std::move(s));
  std::sort(inputs.begin(), inputs.end());
  inputs.erase(std::unique(inputs.begin(), inputs.end()), inputs.end());
  return combine_summaries(inputs.size() == 1 ? inputs.front() : "", std::move(sequences));
}

}  // namespace egotrack::cli
