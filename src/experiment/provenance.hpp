// What a result must carry to say which physics and which inputs produced it: the physics
// fingerprint of each condition (sim/fingerprint.hpp) and of an experiment, the physics code
// hash of the binary (sim::physicsCodeHash), and the content hashes of the files its executors
// read (a Python executor's module). The run manifests (experiment/shard.hpp) record them so that
// --resume and merge refuse to mix runs, and the summaries record the fingerprints and the code
// hash so that `needlebench check-results` can tell a committed result older than the physics or
// its code (experiment/results_check.hpp).
#pragma once

#include <string>
#include <vector>

#include "experiment/config.hpp"

namespace needlebench::execution {
class ExecutorRegistry;
}  // namespace needlebench::execution

namespace needlebench::experiment {

// sim::physicsFingerprint of the scene the condition simulates (sceneSpecFor).
std::string conditionFingerprint(const ResolvedCondition& condition);

// The experiment's fingerprint from its conditions' (in order): their common fingerprint when
// every condition simulates the same scene (so experiments on the same physics share one), else
// "mixed:" and the hash of the list.
std::string experimentFingerprint(const std::vector<std::string>& condition_fingerprints);
std::string experimentFingerprint(const ExperimentConfig& config);

// A file an executor reads: its path (absolute, as the loader holds it) and util::fileHash.
struct FileHash {
  std::string path;
  std::string hash;
  bool operator==(const FileHash& o) const { return path == o.path && hash == o.hash; }
};

// Every file named by a path parameter (ParameterSpec::Kind::kPath) of a condition's executor,
// once, in the order of first use. Throws util::InputError when one cannot be read.
std::vector<FileHash> executorFiles(const ExperimentConfig& config,
                                    const execution::ExecutorRegistry& registry);

}  // namespace needlebench::experiment
