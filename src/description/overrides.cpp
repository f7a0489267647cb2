// Command-line overrides of a loaded experiment: `--set SECTION.KEY=VALUE`, `--trials`, `--seed`.
#include "description/config.hpp"
#include "description/schema.hpp"
#include "execution/registry.hpp"
#include "util/error.hpp"

namespace needlebench::description {

void applySetting(ExperimentConfig& config, const std::string& assignment,
                  const execution::ExecutorRegistry& reg) {
  const std::string where = "--set " + assignment;
  const auto eq = assignment.find('=');
  const auto dot = assignment.find('.');
  if (eq == std::string::npos || dot == std::string::npos || dot > eq || dot == 0 ||
      dot + 1 == eq) {
    throw util::InputError(where + ": expected SECTION.KEY=VALUE, e.g. simulation.timestep=0.001");
  }
  const std::string section = assignment.substr(0, dot);
  const std::string key = assignment.substr(dot + 1, eq - dot - 1);
  YAML::Node value;
  try {
    value = YAML::Load(assignment.substr(eq + 1));
  } catch (const YAML::Exception& e) {
    throw util::InputError(where + ": YAML syntax error in the value: " + e.msg);
  }
  YAML::Node root;
  root[section][key] = value;
  for (ResolvedCondition& c : config.conditions) {
    const Section parent(where, root, "", conditionSectionNames());
    applySections(parent, c, reg);
  }
}

void applySetting(ExperimentConfig& config, const std::string& assignment) {
  applySetting(config, assignment, execution::ExecutorRegistry::builtins());
}

void applyTrialsOverride(ExperimentConfig& config, int trials) {
  if (trials < 1 || trials > kMaxTrials) {
    throw util::InputError("--trials: must be in [1, " + std::to_string(kMaxTrials) + "], got " +
                           std::to_string(trials));
  }
  config.trials = trials;
}

void applySeedOverride(ExperimentConfig& config, std::uint64_t master_seed) {
  config.master_seed = master_seed;
}

void applyOverrides(ExperimentConfig& config, std::optional<int> trials,
                    std::optional<std::uint64_t> master_seed) {
  if (trials) applyTrialsOverride(config, *trials);
  if (master_seed) applySeedOverride(config, *master_seed);
}

}  // namespace needlebench::description
