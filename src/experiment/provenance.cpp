#include "experiment/provenance.hpp"

#include <set>
#include <stdexcept>

#include "execution/registry.hpp"
#include "experiment/trial.hpp"
#include "sim/fingerprint.hpp"
#include "util/error.hpp"
#include "util/hash.hpp"

namespace needlebench::experiment {

std::string conditionFingerprint(const ResolvedCondition& condition) {
  return sim::physicsFingerprint(sceneSpecFor(condition));
}

std::string experimentFingerprint(const std::vector<std::string>& fingerprints) {
  if (fingerprints.empty()) return "";
  bool same = true;
  std::string list;
  for (const std::string& f : fingerprints) {
    same = same && f == fingerprints.front();
    list += f + "\n";
  }
  return same ? fingerprints.front() : "mixed:" + util::contentHash(list);
}

std::string experimentFingerprint(const ExperimentConfig& config) {
  std::vector<std::string> fingerprints;
  for (const ResolvedCondition& c : config.conditions) {
    fingerprints.push_back(conditionFingerprint(c));
  }
  return experimentFingerprint(fingerprints);
}

std::vector<FileHash> executorFiles(const ExperimentConfig& config,
                                    const execution::ExecutorRegistry& registry) {
  std::vector<FileHash> files;
  std::set<std::string> seen;
  for (const ResolvedCondition& c : config.conditions) {
    const execution::ExecutorDescription* d = registry.find(c.executor.type);
    if (d == nullptr) continue;  // the loader has refused it already
    for (const auto& [name, value] : c.executor.parameters.values()) {
      const execution::ParameterSpec* spec = d->parameter(name);
      if (spec == nullptr || spec->kind != execution::ParameterSpec::Kind::kPath) continue;
      const std::string& path = std::get<std::string>(value);
      if (!seen.insert(path).second) continue;
      try {
        files.push_back({path, util::fileHash(path)});
      } catch (const std::runtime_error& e) {
        throw util::InputError(config.source + ": executor." + name + ": " + e.what());
      }
    }
  }
  return files;
}

}  // namespace needlebench::experiment
