#include "runner/provenance.hpp"

#include <mujoco/mujoco.h>
#include <ompl/config.h>

#include <ctime>
#include <set>
#include <stdexcept>

#include "execution/registry.hpp"
#include "runner/trial.hpp"
#include "sim/fingerprint.hpp"
#include "util/build_info.hpp"
#include "util/error.hpp"
#include "util/hash.hpp"

#ifndef NB_COMPILER
#define NB_COMPILER "unknown"
#endif

namespace needlebench::runner {

std::string utcNow() {
  const std::time_t now = std::time(nullptr);
  std::tm tm{};
  ::gmtime_r(&now, &tm);
  char buffer[32];
  std::strftime(buffer, sizeof buffer, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buffer;
}

Metadata collectMetadata() {
  Metadata m;
  m.git_revision = util::buildInfo().revision;
  m.source_state = util::buildInfo().source_state;
  m.mujoco_version = mj_versionString();
  m.ompl_version = std::to_string(OMPL_MAJOR_VERSION) + "." + std::to_string(OMPL_MINOR_VERSION) +
                   "." + std::to_string(OMPL_PATCH_VERSION);
  m.compiler = NB_COMPILER;
  m.date = utcNow();
  return m;
}

std::string conditionFingerprint(const description::ResolvedCondition& condition) {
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

std::string experimentFingerprint(const description::ExperimentConfig& config) {
  std::vector<std::string> fingerprints;
  for (const description::ResolvedCondition& c : config.conditions) {
    fingerprints.push_back(conditionFingerprint(c));
  }
  return experimentFingerprint(fingerprints);
}

std::vector<FileHash> executorFiles(const description::ExperimentConfig& config,
                                    const execution::ExecutorRegistry& registry) {
  std::vector<FileHash> files;
  std::set<std::string> seen;
  for (const description::ResolvedCondition& c : config.conditions) {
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

}  // namespace needlebench::runner
