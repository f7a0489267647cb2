// Sharding: one experiment's trials split over N independent runs of needlebench (other cores,
// other hosts, Slurm array tasks), whose directories `needlebench merge` joins into exactly what
// one unsharded run writes (runner/merge.hpp).
//
// The split. Trial i of condition k, in an experiment of C conditions, runs in shard
//   (i * C + k + floor(i * g / N)) mod N,   g = gcd(C, N).
// Without the floor term this is round robin over (trial, condition) in trial-major order:
// balanced overall, but when g > 1 each condition would only visit N / g of the shards. The shift
// by one shard every N / g trials makes every block of N consecutive trials of a condition visit
// every shard once. So each shard holds floor or ceil(T / N) trials of each condition and floor
// or ceil(C * T / N) trials in all, and the assignment does not depend on T (a sharded run can
// grow with --trials and --resume). A trial keeps its unsharded seed, trialSeed(master, k, i).
// A list file is split the same way, experiment by experiment.
//
// A shard's run directory OUT holds what any run writes (OUT/<experiment>/trials.jsonl, partial
// summaries) plus the manifest OUT/shard.json, which lets merge and --resume check that shards
// belong together:
//   {"format": "needlebench-shard-2", "shard": {"index": K, "count": N},
//    "git_revision": ..., "source_state": ..., "physics_code": ..., "mujoco_version": ...,
//    "ompl_version": ..., "compiler": ..., "jobs": J, "experiments": [{"name": ..., "source": ...,
//    "source_text": <the file's content>, "settings": [--set assignments], "master_seed": ...,
//    "trials": ..., "conditions": ..., "physics_fingerprint": ..., "executor_files": [{"path": ...,
//    "hash":
//    ...}], "wall_time": s}, ...]}
// An unsharded run writes the same manifest for each experiment, OUT/<experiment>/manifest.json
// (format "needlebench-run-1", no "shard", one experiment), so that its --resume is checked too.
// Git revision, source state and physics code hash are the binary's (util/build_info.hpp,
// sim::physicsCodeHash), baked in at build time. A manifest written before the code hash was
// recorded reads with an empty physics_code, which matches no binary's.
#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "description/config.hpp"
#include "runner/provenance.hpp"

namespace needlebench::runner {

struct ShardSpec {
  int index = 0;  // K, 0 <= K < count
  int count = 1;  // N
};

inline bool operator==(const ShardSpec& a, const ShardSpec& b) {
  return a.index == b.index && a.count == b.count;
}

inline constexpr int kMaxShards = 100000;

// Parses "K/N" (decimal, 0 <= K < N <= kMaxShards). Throws util::InputError
// "--shard 'TEXT': ..." otherwise.
ShardSpec parseShardSpec(const std::string& text);
std::string shardText(const ShardSpec& shard);  // "K/N"

// The shard (0 .. shards-1) that runs trial `trial` of condition `condition` of an experiment
// with `conditions` conditions.
int shardOfTrial(int condition, int trial, int conditions, int shards);

// One experiment of a shard's run, with --trials and --seed applied.
struct ShardExperiment {
  std::string name;
  std::string source;
  std::string source_text;
  std::vector<std::string> settings;  // --set SECTION.KEY=VALUE, applied after loading
  std::uint64_t master_seed = 0;
  int trials = 0;
  int conditions = 0;
  std::string physics_fingerprint;       // experimentFingerprint (runner/provenance.hpp)
  std::vector<FileHash> executor_files;  // executorFiles: e.g. a Python executor's module
  double wall_time = 0;                  // s, summed over this shard's runs (resumes included)
};

struct ShardManifest {
  ShardSpec shard;  // 0/1 in an unsharded run's manifest
  std::string git_revision;
  std::string source_state;
  std::string physics_code;  // sim::physicsCodeHash of the binary that ran it
  std::string mujoco_version;
  std::string ompl_version;
  std::string compiler;
  int jobs = 1;
  std::vector<ShardExperiment> experiments;
};

// The manifest of `shard` for experiments whose overrides and settings (metadata.settings) are
// already applied; `registry` names their executor types (for executor_files).
ShardManifest makeShardManifest(const ShardSpec& shard,
                                const std::vector<description::ExperimentConfig>& experiments,
                                const Metadata& metadata, int jobs,
                                const execution::ExecutorRegistry& registry);

std::filesystem::path shardManifestPath(
    const std::filesystem::path& run_dir);  // run_dir/shard.json
void writeShardManifest(const std::filesystem::path& run_dir, const ShardManifest& manifest);
// Absent: nullopt. Unreadable or malformed: util::InputError naming the file.
std::optional<ShardManifest> readShardManifest(const std::filesystem::path& run_dir);

// An unsharded run's manifest of one experiment: experiment_dir/manifest.json.
std::filesystem::path runManifestPath(const std::filesystem::path& experiment_dir);
void writeRunManifest(const std::filesystem::path& experiment_dir, const ShardManifest& manifest);
std::optional<ShardManifest> readRunManifest(const std::filesystem::path& experiment_dir);

// The first way in which run `a` (called `a_name` in the text) differs from run `b`: shard
// count, experiments, their sources and contents, --set settings, master seeds, trials (if
// `compare_trials`), physics fingerprints, executor files, physics code, code revision and source
// state (if `compare_revision`) and library versions. Shard index, jobs and wall times do not
// count. Empty when they are runs of the same thing. E.g. "master seed of 'smoke': 7 in B, 2020
// in A (a different --seed)".
std::string manifestDifference(const ShardManifest& a, const std::string& a_name,
                               const ShardManifest& b, const std::string& b_name,
                               bool compare_trials, bool compare_revision = true);

}  // namespace needlebench::runner
