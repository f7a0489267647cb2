#include "runner/run_checks.hpp"

#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <optional>
#include <string>
#include <system_error>
#include <thread>
#include <vector>

#include "execution/registry.hpp"
#include "runner/trial_log.hpp"
#include "util/error.hpp"
#include "util/utf8.hpp"

namespace needlebench::runner {

void checkBatchOptions(const description::ExperimentConfig& config, const BatchOptions& options) {
  if (options.out_dir.empty()) throw util::InputError("no output directory given");
  if (options.jobs < 0) {
    throw util::InputError("--jobs: must be >= 0, got " + std::to_string(options.jobs));
  }
  for (int k : options.only_conditions) {
    if (k < 0 || k >= static_cast<int>(config.conditions.size())) {
      throw util::InputError("--condition " + std::to_string(k) + ": not in experiment '" +
                             config.name + "' (it has " + std::to_string(config.conditions.size()) +
                             ", numbered from 0)");
    }
  }
}

int workerCount(const BatchOptions& options) {
  return options.jobs == 0 ? static_cast<int>(std::thread::hardware_concurrency()) : options.jobs;
}

namespace {

bool holdsTrials(const std::filesystem::path& log) {
  std::error_code ec;
  return std::filesystem::exists(log, ec) && std::filesystem::file_size(log, ec) > 0;
}

const execution::ExecutorRegistry& registryOf(const BatchOptions& options) {
  return options.registry != nullptr ? *options.registry : execution::ExecutorRegistry::builtins();
}

// The experiment file's text and the --set settings are kept in the run's JSON manifests and
// summaries: they must be UTF-8 (refused naming the file, line and column of the first bad byte).
void checkUtf8(const description::ExperimentConfig& config, const Metadata& metadata) {
  auto hex = [](unsigned char c) {
    char buf[8];
    std::snprintf(buf, sizeof(buf), "0x%02X", c);
    return std::string(buf);
  };
  if (const std::optional<std::size_t> at = util::firstInvalidUtf8(config.source_text)) {
    throw util::InputError(config.source + ":" + util::lineColumnOf(config.source_text, *at) +
                           ": invalid UTF-8 byte " +
                           hex(static_cast<unsigned char>(config.source_text[*at])) +
                           " (an experiment file must be UTF-8: its text is kept in the run's "
                           "JSON manifest)");
  }
  for (const std::string& setting : metadata.settings) {
    if (const std::optional<std::size_t> at = util::firstInvalidUtf8(setting)) {
      throw util::InputError("--set '" + setting.substr(0, *at) + "...': invalid UTF-8 byte " +
                             hex(static_cast<unsigned char>(setting[*at])) + " at byte " +
                             std::to_string(*at + 1));
    }
  }
}

// The trials an experiment's directory already holds, read as the run will read them (--resume):
// a corrupt record or one of another experiment, label or seed is refused here.
void checkTrials(const std::filesystem::path& dir, const description::ExperimentConfig& config,
                 const BatchOptions& options) {
  const std::filesystem::path log = dir / "trials.jsonl";
  if (!holdsTrials(log)) return;
  if (!options.resume) {
    throw util::InputError(log.string() +
                           " already holds trials of an earlier run: pass --resume to "
                           "continue it, or choose another --out");
  }
  readTrials(log, config);
}

// Unsharded: checks each experiment's directory against the run about to start; returns the
// manifests to write (wall times carried over from the run being resumed). Writes nothing.
std::vector<ShardManifest> checkUnshardedRun(
    const std::filesystem::path& run_dir,
    const std::vector<description::ExperimentConfig>& effective, const BatchOptions& options,
    const Metadata& metadata) {
  std::vector<ShardManifest> manifests;
  for (const description::ExperimentConfig& config : effective) {
    const std::filesystem::path dir = run_dir / config.name;
    const std::filesystem::path log = dir / "trials.jsonl";
    ShardManifest manifest = makeShardManifest(ShardSpec{}, {config}, metadata,
                                               workerCount(options), registryOf(options));
    if (holdsTrials(log)) {
      if (!options.resume) checkTrials(dir, config, options);  // refuses without --resume
      const std::string path = runManifestPath(dir).string();
      const std::optional<ShardManifest> recorded = readRunManifest(dir);
      if (!recorded) {
        throw util::InputError(log.string() + ": trials without " + path +
                               " (an older needlebench's run): nothing to check them against; "
                               "choose another --out");
      }
      const std::string difference =
          manifestDifference(manifest, "this run", *recorded, path, /*compare_trials=*/false);
      if (!difference.empty()) {
        throw util::InputError(path + ": another run's trials: " + difference +
                               "; choose another --out");
      }
      manifest.experiments.front().wall_time = recorded->experiments.front().wall_time;
      checkTrials(dir, config, options);
    }
    manifests.push_back(std::move(manifest));
  }
  return manifests;
}

// Everything a run checks before its first trial, writing nothing: the options of every
// experiment, OUT against the run about to start (a shard's directory for an unsharded run or the
// reverse, another shard, another run's manifest, the trials a --resume reads), and returns the
// manifests the run writes: OUT/shard.json (sharded) or each experiment's manifest.json.
std::vector<ShardManifest> checkRun(const std::filesystem::path& run_dir,
                                    const std::vector<description::ExperimentConfig>& experiments,
                                    const BatchOptions& options, const Metadata& metadata) {
  if (options.out_dir.empty()) throw util::InputError("no output directory given");
  checkOutputDirectory(run_dir, "--out " + run_dir.string());
  std::vector<description::ExperimentConfig> effective = experiments;
  for (description::ExperimentConfig& config : effective) {
    description::applyOverrides(config, options.trials_override, options.seed_override);
    checkBatchOptions(config, options);
    checkUtf8(config, metadata);
  }
  const std::string path = shardManifestPath(run_dir).string();
  const std::optional<ShardManifest> recorded = readShardManifest(run_dir);
  if (!options.shard) {
    if (recorded) {
      throw util::InputError(path + ": this directory holds shard " + shardText(recorded->shard) +
                             ": pass --shard " + shardText(recorded->shard) +
                             " (and --resume to continue it), or choose another --out");
    }
    return checkUnshardedRun(run_dir, effective, options, metadata);
  }
  ShardManifest manifest = makeShardManifest(*options.shard, effective, metadata,
                                             workerCount(options), registryOf(options));
  // As with trials.jsonl, a directory without trials holds no earlier run.
  bool any_trials = false;
  std::string unsharded_log;
  for (const description::ExperimentConfig& config : effective) {
    const std::filesystem::path log = run_dir / config.name / "trials.jsonl";
    if (holdsTrials(log)) {
      any_trials = true;
      if (unsharded_log.empty()) unsharded_log = log.string();
    }
  }
  if (recorded && (options.resume || any_trials)) {
    if (!options.resume) {
      throw util::InputError(path + " already holds shard " + shardText(recorded->shard) +
                             " of an earlier run: pass --resume to continue it, or choose "
                             "another --out");
    }
    if (!(recorded->shard == manifest.shard)) {
      throw util::InputError(path + ": this directory holds shard " + shardText(recorded->shard) +
                             ", not " + shardText(manifest.shard) + ": choose another --out");
    }
    const std::string difference =
        manifestDifference(manifest, "this run", *recorded, path, /*compare_trials=*/false);
    if (!difference.empty()) {
      throw util::InputError(path + ": another run's shard: " + difference +
                             "; choose another --out");
    }
    for (std::size_t i = 0; i < manifest.experiments.size(); ++i) {
      manifest.experiments[i].wall_time = recorded->experiments[i].wall_time;
    }
    for (const description::ExperimentConfig& config : effective) {
      checkTrials(run_dir / config.name, config, options);
    }
  } else if (!recorded && any_trials) {
    throw util::InputError(unsharded_log +
                           " holds trials of an unsharded run: choose another "
                           "--out for shard " +
                           shardText(manifest.shard));
  }
  return {manifest};
}

}  // namespace

std::vector<ShardManifest> prepareRun(const std::filesystem::path& run_dir,
                                      const std::vector<description::ExperimentConfig>& experiments,
                                      const BatchOptions& options, const Metadata& metadata) {
  std::vector<ShardManifest> manifests = checkRun(run_dir, experiments, options, metadata);
  if (options.shard) {
    writeShardManifest(run_dir, manifests.front());
  } else {
    for (std::size_t e = 0; e < experiments.size(); ++e) {
      writeRunManifest(run_dir / experiments[e].name, manifests[e]);
    }
  }
  return manifests;
}

void checkOutputDirectory(const std::filesystem::path& dir, const std::string& what) {
  std::error_code ec;
  for (std::filesystem::path p = dir; !p.empty(); p = p.parent_path()) {
    const std::filesystem::file_status st = std::filesystem::status(p, ec);
    if (st.type() == std::filesystem::file_type::not_found) {
      if (p == p.parent_path()) break;
      continue;
    }
    if (st.type() != std::filesystem::file_type::directory) {
      throw util::InputError(what + ": " + p.string() + " exists and is not a directory");
    }
    if (::access(p.c_str(), W_OK | X_OK) != 0) {
      throw util::InputError(what + ": " + p.string() + " is not writable (" +
                             std::strerror(errno) + ")");
    }
    return;
  }
}

void validateRun(const std::vector<description::ExperimentConfig>& experiments,
                 const BatchOptions& options, const Metadata& metadata) {
  checkRun(std::filesystem::path(options.out_dir), experiments, options, metadata);
}

}  // namespace needlebench::runner
