// What a run checks before its first trial (validateRun, batch.hpp), shared by runBatch and
// runExperiments; the runner's own, not an API.
#pragma once

#include <filesystem>
#include <vector>

#include "description/config.hpp"
#include "runner/batch.hpp"
#include "runner/provenance.hpp"
#include "runner/shard.hpp"

namespace needlebench::runner {

// The options that do not depend on OUT: an output directory, --jobs and --condition. Throws
// util::InputError.
void checkBatchOptions(const description::ExperimentConfig& config, const BatchOptions& options);

// The worker threads of `options` (0: one per hardware thread).
int workerCount(const BatchOptions& options);

// Checks everything validateRun checks, then writes the manifests, before the first trial:
// OUT/shard.json (sharded) or each experiment's manifest.json. Returns them.
std::vector<ShardManifest> prepareRun(const std::filesystem::path& run_dir,
                                      const std::vector<description::ExperimentConfig>& experiments,
                                      const BatchOptions& options, const Metadata& metadata);

}  // namespace needlebench::runner
