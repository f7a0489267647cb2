// needlebench merge: joins shard directories (needlebench run --shard K/N, experiment/shard.hpp)
// into one run directory holding what an unsharded run of the same file writes: for every
// experiment, trials.jsonl with the same records (sorted by condition and trial, as the runner
// sorts them), summary.{md,csv,json} and OUT/README.md written through the runner's own code
// (writeBatchSummaries, writeRunReadme), so that they are byte-identical but for timing: the
// date, the jobs (the shards' sum) and the wall time (the longest shard's).
//
// Refused with util::InputError (exit 2) before OUT is touched: a directory without a shard
// manifest; shards of different runs (experiment files, paths, --set settings, master seeds,
// trials, shard counts, physics fingerprints, executor files, code revisions, source states or
// library versions); shards whose physics fingerprint is not this binary's (it writes the
// summaries); a shard given twice or a trial present in two shards; a trial in the wrong shard;
// missing trials (listed compactly); an OUT that exists, is not empty and was not written by
// merge, or that contains a shard directory. The shards' --set settings are applied again.
//
// OUT is built in a temporary sibling directory and renamed into place (swapped atomically with
// an earlier merge's OUT), so OUT is never a partial result. OUT/merge.json records the shards.
#pragma once

#include <filesystem>
#include <vector>

#include "experiment/report.hpp"

namespace needlebench::execution {
class ExecutorRegistry;
}  // namespace needlebench::execution

namespace needlebench::experiment {

struct MergeResult {
  std::vector<ExperimentSummary> summaries;  // in the order of the experiment list
  int shards = 0;
  int trials = 0;  // records written, all experiments
};

// The experiment files are read again with `registry` (the built-ins without one).
MergeResult mergeShards(const std::filesystem::path& out,
                        const std::vector<std::filesystem::path>& shard_dirs);
MergeResult mergeShards(const std::filesystem::path& out,
                        const std::vector<std::filesystem::path>& shard_dirs,
                        const execution::ExecutorRegistry& registry);

}  // namespace needlebench::experiment
