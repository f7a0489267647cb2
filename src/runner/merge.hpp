// needlebench merge: joins shard directories (needlebench run --shard K/N, runner/shard.hpp)
// into one run directory holding what an unsharded run of the same file writes: for every
// experiment, trials.jsonl with the same records (sorted by condition and trial, as the runner
// sorts them), summary.{md,csv,json} and OUT/README.md written by the code an unsharded run's
// are (the RunReporter, reports/summary_writer.hpp), so that they are byte-identical but for
// timing: the
// date, the jobs (the shards' sum) and the wall time (the longest shard's).
//
// Refused with util::InputError (exit 2) before OUT is touched: a directory without a shard
// manifest; a shard whose physics code (sim::physicsCodeHash) or physics fingerprint is not this
// binary's (it writes the summaries); shards of different runs (experiment files, paths, --set
// settings, master seeds, trials, shard counts, physics fingerprints, executor files or library
// versions); a shard given twice or a trial present in two shards, or twice in one shard's
// trials.jsonl (readTrials); a trial in the wrong shard; missing trials (listed compactly); an
// OUT that exists, is not empty and was not written by merge, or that contains a shard
// directory. The shards' --set settings are applied again.
//
// Shards of another git revision or source state than this binary's, with the same physics code,
// are merged: MergeResult::warnings says which, and the summaries and merge.json name every
// revision.
//
// OUT is built in a temporary sibling directory and renamed into place (swapped atomically with
// an earlier merge's OUT), so OUT is never a partial result. OUT/merge.json records the shards:
// their directories and revisions, the physics code, the merging binary's revision and the
// warnings.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "runner/batch.hpp"

namespace needlebench::execution {
class ExecutorRegistry;
}  // namespace needlebench::execution

namespace needlebench::runner {

struct MergeResult {
  int shards = 0;
  int trials = 0;  // records written, all experiments
  // One line per shard run by another revision or source state than this binary (same physics
  // code), e.g. "shard 1/4 (DIR) was run by git abc, this needlebench is git def; ...".
  std::vector<std::string> warnings;
};

// The experiment files are read again with `registry`; `reporter` writes the summaries and the
// README into the staging directory (reports::mergeShards passes the one runExperiments uses).
MergeResult mergeShards(const std::filesystem::path& out,
                        const std::vector<std::filesystem::path>& shard_dirs,
                        const execution::ExecutorRegistry& registry, RunReporter& reporter);

}  // namespace needlebench::runner
