// egotrack: detect and track objects that move on their own in video from a moving camera.
#include <algorithm>
#include <cstdio>
#include <exception>
#include <utility>
#include <vector>

#include <spdlog/spdlog.h>

#if defined(__GLIBC__)
#include <malloc.h>
#endif

#include "cli.hpp"
#include "progress.hpp"
#include "run_control.hpp"
#include "egotrack/core/error.hpp"

namespace egotrack::cli {
namespace {
std::vector<std::pair<int, CommandSetup>>& registry() {
  static std::vector<std::pair<int, CommandSetup>> commands;
  return commands;
}
}  // namespace

bool register_command(int order, CommandSetup setup) {
  registry().emplace_back(order, std::move(setup));
  return true;
}

GlobalOptions& global_options() {
  static GlobalOptions options;
  return options;
}

void with_logging(const std::function<void()>& run) {
  setup_logging(global_options().verbosity, global_options().quiet);
  run();
}

}  // namespace egotrack::cli

int main(int argc, char** argv) {
  using namespace egotrack;
#if defined(__GLIBC__)
  // OpenCV allocates its per-call temporaries (Harris, DIS, SGBM: 0.1-4 MB a frame) itself.
  // With glibc's adaptive thresholds, whether they are mapped and zero-filled anew every frame
  // or reused from the heap flips with unrelated changes to the heap's layout (measured on the
  // stereo path at 320x240: 10.6k or 35.5k page faults over 60 frames, 13 % more CPU).
  // Fixed thresholds keep them in the heap: the process holds its peak memory instead.
  mallopt(M_MMAP_THRESHOLD, 32 << 20);
  mallopt(M_TRIM_THRESHOLD, 64 << 20);
#endif
  CLI::App app{"egotrack: detect and track objects that move on their own in video from a moving camera.\n"
               "Run 'egotrack <command> --help' for the options of a command."};
  app.require_subcommand(1);
  app.fallthrough();  // global flags (-q, -v) may also follow the subcommand
  app.set_version_flag("--version", "egotrack 0.1.0");
  auto& global = cli::global_options();
  app.add_flag("-q,--quiet", global.quiet, "No progress line")->trigger_on_parse();
  app.add_flag("-v,--verbose", global.verbosity, "More log output (repeat for more)")->trigger_on_parse();

  auto commands = cli::registry();
  std::stable_sort(commands.begin(), commands.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
  for (auto& [order, setup] : commands) setup(app);

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    // --help and --version are not errors: CLI11 prints them.
    if (e.get_exit_code() == static_cast<int>(CLI::ExitCodes::Success)) return app.exit(e);
    // One line like every other error (CLI11's own exit() adds "Run with --help ...").
    std::fprintf(stderr, "egotrack: error: %s\n", e.what());
    return e.get_exit_code();
  } catch (const cli::RunInterrupted& e) {
    std::fprintf(stderr, "egotrack: %s\n", e.what());
    return e.exit_code();
  } catch (const InputError& e) {
    std::fprintf(stderr, "egotrack: error: %s\n", e.what());
    return 1;
  } catch (const ConfigError& e) {
    std::fprintf(stderr, "egotrack: error: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "egotrack: error: %s\n", e.what());
    return 1;
  }
  return 0;
}
