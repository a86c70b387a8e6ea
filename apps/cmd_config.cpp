// egotrack config: print the effective configuration as YAML, or check a config file.
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "cli.hpp"
#include "egotrack/config.hpp"
#include "egotrack/core/error.hpp"

namespace {

struct ConfigOptions {
  bool dump = false;
  std::string config;
  std::string check;
  std::string format = "yaml";
  std::vector<std::string> overrides;
};

void setup(CLI::App& app) {
  auto options = std::make_shared<ConfigOptions>();
  auto* cmd = app.add_subcommand("config", "Print the effective configuration as YAML, or check a config file");
  cmd->footer(
      "Examples:\n"
      "  egotrack config --dump > my.yaml            defaults, every key with its meaning\n"
      "  egotrack config --dump --config my.yaml     my.yaml applied over the defaults\n"
      "  egotrack config --check my.yaml             exit status 0 when my.yaml is valid\n"
      "  egotrack track INPUT --config my.yaml       use it");
  auto* dump = cmd->add_flag("--dump", options->dump, "Print the effective configuration (defaults, or --config FILE over them)");
  auto* check = cmd->add_option("--check", options->check, "Validate FILE: unknown keys, wrong types, out-of-range values")
                    ->type_name("FILE");
  cmd->add_option("--config", options->config, "YAML file applied over the defaults")->type_name("FILE")->needs(dump);
  cmd->add_option("--set", options->overrides, "Override one key after the file, e.g. --set filter.n_max=8000 (repeatable)")
      ->type_name("KEY=VALUE")
      ->needs(dump);
  cmd->add_option("--format", options->format, "Output of --dump: yaml, or markdown (the table of docs/configuration.md)")
      ->check(CLI::IsMember({"yaml", "markdown"}))
      ->needs(dump);
  dump->excludes(check);
  cmd->callback([options] {
    using namespace egotrack;
    if (!options->dump && options->check.empty()) {
      throw egotrack::ConfigError("config: give --dump or --check FILE (see egotrack config --help)");
    }
    if (!options->check.empty()) {
      (void)load_config(options->check);
      if (!egotrack::cli::global_options().quiet) std::printf("%s: ok\n", options->check.c_str());
      return;
    }
    const Config config = load_effective_config(options->config, options->overrides);
    const std::string text = options->format == "markdown" ? dump_config_markdown(config) : dump_config_yaml(config);
    std::fwrite(text.data(), 1, text.size(), stdout);
  });
}

const bool registered = egotrack::cli::register_command(80, setup);

}  // namespace
