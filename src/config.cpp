#include "egotrack/config.hpp"

#include "core/config_codec.hpp"

namespace egotrack {
namespace {

const config_codec::Codec<Config>& codec() { return config_codec::Codec<Config>::instance(); }

}  // namespace

void validate(const Config& config) { config_codec::Codec<Config>::validate(config); }

const std::vector<ConfigKey>& config_keys() { return codec().keys(); }
const std::vector<ConfigSection>& config_sections() { return codec().sections(); }

std::string dump_config_yaml(const Config& config) { return codec().dump_yaml(config); }
std::string dump_config_markdown(const Config& config) { return codec().dump_markdown(config); }

Config parse_config_yaml(std::string_view text, std::string_view source, Config base) {
  return codec().parse_yaml(text, source, std::move(base));
}

Config load_config(const std::filesystem::path& file, Config base) { return codec().load_file(file, std::move(base)); }

std::string get_config_value(const Config& config, std::string_view key) { return codec().get(config, key); }

void set_config_value(Config& config, std::string_view key, std::string_view value) { codec().set(config, key, value); }

Config load_effective_config(const std::filesystem::path& file, const std::vector<std::string>& overrides) {
  return codec().effective(file, overrides);
}

}  // namespace egotrack
