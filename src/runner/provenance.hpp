// What a result must carry to say which physics and which inputs produced it: the physics
// fingerprint of each condition (sim/fingerprint.hpp) and of an experiment, the physics code
// hash of the binary (sim::physicsCodeHash), and the content hashes of the files its executors
// read (a Python executor's module). The run manifests (runner/shard.hpp) record them so that
// --resume and merge refuse to mix runs, and the summaries record the fingerprints and the code
// hash so that `needlebench check-results` can tell a committed result older than the physics or
// its code (reports/results_check.hpp).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "description/config.hpp"

namespace needlebench::execution {
class ExecutorRegistry;
}  // namespace needlebench::execution

namespace needlebench::runner {

// Where and how the results were produced; written into every summary.
struct Metadata {
  // The build's (util/build_info.hpp): `git describe --always --dirty` of the tree it was built
  // from, and "clean" or a hash of the uncommitted diff ("diff:...") or of the tree ("tree:...").
  std::string git_revision;
  std::string source_state;
  std::vector<std::string> settings;  // the --set assignments applied to every condition
  std::string mujoco_version;
  std::string ompl_version;
  std::string compiler;
  std::uint64_t master_seed = 0;
  int trials = 0;  // per condition
  int jobs = 1;
  double wall_time = 0;  // s, of the call that wrote the summary
  std::string date;      // ISO 8601, UTC
  std::string command;   // command line, if the caller sets it
};

// Fills git revision and source state (baked in at build time), MuJoCo and OMPL versions,
// compiler and the current date.
Metadata collectMetadata();
std::string utcNow();  // "2024-05-01T12:34:56Z"

// sim::physicsFingerprint of the scene the condition simulates (sceneSpecFor).
std::string conditionFingerprint(const description::ResolvedCondition& condition);

// The experiment's fingerprint from its conditions' (in order): their common fingerprint when
// every condition simulates the same scene (so experiments on the same physics share one), else
// "mixed:" and the hash of the list.
std::string experimentFingerprint(const std::vector<std::string>& condition_fingerprints);
std::string experimentFingerprint(const description::ExperimentConfig& config);

// A file an executor reads: its path (absolute, as the loader holds it) and util::fileHash.
struct FileHash {
  std::string path;
  std::string hash;
  bool operator==(const FileHash& o) const { return path == o.path && hash == o.hash; }
};

// Every file named by a path parameter (ParameterSpec::Kind::kPath) of a condition's executor,
// once, in the order of first use. Throws util::InputError when one cannot be read.
std::vector<FileHash> executorFiles(const description::ExperimentConfig& config,
                                    const execution::ExecutorRegistry& registry);

}  // namespace needlebench::runner
