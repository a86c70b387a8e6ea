#pragma once
// The egotrack program's subcommands register themselves here (one apps/cmd_<name>.cpp
// each), so adding a command touches no shared file.

#include <functional>
#include <string>

#include <CLI/CLI.hpp>

namespace egotrack::cli {

/// Adds one subcommand to `app` and sets its callback. The callback throws InputError /
/// ConfigError for bad input, which main() prints as a one-line error with exit code 1.
using CommandSetup = std::function<void(CLI::App& app)>;

/// Registers a subcommand; `order` sorts them in --help. Call from a namespace-scope
/// initialiser: `const bool registered = register_command(10, setup_track);`.
bool register_command(int order, CommandSetup setup);

/// Global options every subcommand can read.
struct GlobalOptions {
  bool quiet = false;
  int verbosity = 0;  ///< -v count.
};
GlobalOptions& global_options();

/// Sets up logging from the global options (-q, -v), then runs `run(options)`: the callback
/// of every command that processes sequences.
void with_logging(const std::function<void()>& run);

}  // namespace egotrack::cli
