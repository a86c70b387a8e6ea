#pragma once
// Which sequences `egotrack track` runs and how their summaries combine: a dataset root's
// sequences (any layout, io/dataset_layout.hpp), the I-th of N shares of them (--shard, for
// Slurm job arrays and GNU parallel), and the merge of the shards' summaries
// (`egotrack summary merge`).

#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "egotrack/io/dataset_layout.hpp"

namespace egotrack::cli {

/// --shard I/N: the I-th (0-based) of N shares.
struct Shard {
  int index = 0;
  int count = 1;
  [[nodiscard]] bool sharded() const { return count > 1; }
};

/// Parses "I/N" with 0 <= I < N (Slurm's $SLURM_ARRAY_TASK_ID/$SLURM_ARRAY_TASK_COUNT for
/// --array=0-(N-1)); ConfigError "--shard (3/2) ..." otherwise.
[[nodiscard]] Shard parse_shard(const std::string& text);

/// The sequences of share `shard`: every N-th of `all` (in its stable, sorted order) starting
/// at I. The N shares are disjoint and together are `all`; their sizes differ by at most one.
[[nodiscard]] std::vector<DatasetSequence> select_shard(const std::vector<DatasetSequence>& all, Shard shard);

/// A dataset run's summary: `sequences` (per-sequence summaries, sorted by name) with the
/// totals of frames, seconds, frames/s and dropped frames.
[[nodiscard]] nlohmann::json combine_summaries(const std::string& input, nlohmann::json sequences);

/// Merges summary.json files: per-sequence ones (with "sequence") and dataset or shard ones
/// (with "sequences"). A sequence named twice keeps the last file's entry (a rerun). Throws
/// InputError naming a file that is missing or not a summary.
[[nodiscard]] nlohmann::json merge_summaries(const std::vector<std::filesystem::path>& files);

}  // namespace egotrack::cli
