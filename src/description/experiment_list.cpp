// Loading experiment files and list files (`include: [file, ...]`).
#include <filesystem>
#include <set>

#include "description/config.hpp"
#include "description/document.hpp"
#include "description/schema.hpp"
#include "execution/registry.hpp"
#include "util/error.hpp"

namespace needlebench::description {

ExperimentConfig loadExperiment(const std::string& path, const execution::ExecutorRegistry& reg) {
  const std::string text = readText(path);
  const YAML::Node root = parseYaml(path, text);
  if (root.IsMap() && root["include"].IsDefined()) {
    throw util::InputError(location(path, root["include"].Mark()) +
                           ": key 'include': this is a list file; load it as a list");
  }
  return parseExperimentNode(path, text, root, reg);
}

ExperimentConfig parseExperimentText(const std::string& source, const std::string& text,
                                     const execution::ExecutorRegistry& reg) {
  const YAML::Node root = parseYaml(source, text);
  if (root.IsMap() && root["include"].IsDefined()) {
    throw util::InputError(location(source, root["include"].Mark()) +
                           ": key 'include': this is a list file, not an experiment");
  }
  return parseExperimentNode(source, text, root, reg);
}

std::vector<ExperimentConfig> loadExperimentList(const std::string& path,
                                                 const execution::ExecutorRegistry& reg) {
  const std::string text = readText(path);
  const YAML::Node root = parseYaml(path, text);
  if (!(root.IsMap() && root["include"].IsDefined())) {
    return {parseExperimentNode(path, text, root, reg)};
  }
  const Section top(path, root, "", documentKeys("include"));
  const YAML::Node include = top.get("include");
  if (!include.IsSequence() || include.size() == 0) {
    top.fail("include", "expected a non-empty list of experiment files, got " + describe(include));
  }
  const std::filesystem::path dir = std::filesystem::path(path).parent_path();
  std::vector<ExperimentConfig> list;
  std::set<std::string> names;
  for (std::size_t i = 0; i < include.size(); ++i) {
    const std::string key = "include[" + std::to_string(i) + "]";
    if (!include[i].IsScalar()) {
      failAt(path, include[i].Mark(), key, "expected a file name, got " + describe(include[i]));
    }
    const std::string file = (dir / include[i].Scalar()).string();
    std::string sub_text;
    try {
      sub_text = readText(file);
    } catch (const util::InputError& e) {
      // Name the list's entry, where the fix goes.
      failAt(path, include[i].Mark(), key, e.what());
    }
    const YAML::Node sub = parseYaml(file, sub_text);
    if (sub.IsMap() && sub["include"].IsDefined()) {
      failAt(path, include[i].Mark(), key, "'" + file + "' is itself a list file");
    }
    ExperimentConfig config = parseExperimentNode(file, sub_text, sub, reg);
    if (!names.insert(config.name).second) {
      failAt(path, include[i].Mark(), key,
             "experiment name '" + config.name + "' appears twice in the list");
    }
    list.push_back(std::move(config));
  }
  return list;
}

ExperimentConfig loadExperiment(const std::string& path) {
  return loadExperiment(path, execution::ExecutorRegistry::builtins());
}
ExperimentConfig parseExperimentText(const std::string& source, const std::string& text) {
  return parseExperimentText(source, text, execution::ExecutorRegistry::builtins());
}
std::vector<ExperimentConfig> loadExperimentList(const std::string& path) {
  return loadExperimentList(path, execution::ExecutorRegistry::builtins());
}

}  // namespace needlebench::description
