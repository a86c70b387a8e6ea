// egotrack summary merge: combine the summary.json files of shards (or of single sequences)
// into one dataset summary, as an unsharded run writes it.
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "cli.hpp"
#include "cli_common.hpp"
#include "egotrack/io/atomic_file.hpp"
#include "track_inputs.hpp"

namespace egotrack::cli {
namespace {

struct SummaryArgs {
  std::vector<std::string> files;
  std::string out;
};

void setup(CLI::App& app) {
  auto a = std::make_shared<SummaryArgs>();
  auto* cmd = app.add_subcommand("summary", "Work with summary.json files");
  cmd->require_subcommand(1);
  auto* merge = cmd->add_subcommand("merge", "Merge per-sequence or per-shard summary.json files into one");
  merge->footer("Example: egotrack summary merge out/*/summary.json -o out/summary.json");
  merge->add_option("FILES", a->files, "summary.json files (per sequence, per shard, or of a dataset)")->required();
  merge->add_option("-o,--output", a->out, "Write the merged summary here (default: standard output)");
  merge->callback([a] {
    std::vector<fs::path> files(a->files.begin(), a->files.end());
    const json merged = merge_summaries(files);
    const std::string text = merged.dump(2) + "\n";
    if (a->out.empty()) {
      std::fwrite(text.data(), 1, text.size(), stdout);
      return;
    }
    AtomicFile out{fs::path(a->out)};
    out.stream() << text;
    out.commit();
    fmt::print(stderr, "{} sequences, {} frames -> {}\n", merged["sequences"].size(), merged["frames"].get<long long>(),
               a->out);
  });
}

const bool registered = register_command(70, setup);

}  // namespace
}  // namespace egotrack::cli
