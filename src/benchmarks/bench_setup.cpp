#include "benchmarks/bench_setup.hpp"

#include <filesystem>
#include <system_error>

#include "runner/tracker_factory.hpp"
#include "util/error.hpp"

namespace needlebench::benchmarks {

void makeDumpDirectory(const std::string& dir) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec || !std::filesystem::is_directory(dir)) {
    throw util::InputError(dir + ": cannot create directory");
  }
}

description::ResolvedCondition benchCondition(const std::string& file, std::optional<int> condition,
                                              const std::vector<std::string>& settings,
                                              const execution::ExecutorRegistry& registry,
                                              bool images_only) {
  description::ExperimentConfig config;
  int index = 0;
  if (condition) {
    const auto experiments = description::loadExperimentList(file, registry);
    if (experiments.size() != 1) {
      throw util::InputError(file + ": bench needs a single experiment, not a list file");
    }
    config = experiments.front();
    if (*condition < 0 || *condition >= static_cast<int>(config.conditions.size())) {
      throw util::InputError(file + ": --condition " + std::to_string(*condition) +
                             " out of range (the experiment has " +
                             std::to_string(config.conditions.size()) + " conditions)");
    }
    index = *condition;
  } else {
    config.conditions.resize(1);
    config.conditions.front().tracker.type = description::TrackerType::kStereo;
  }
  for (const auto& s : settings) description::applySetting(config, s, registry);
  const description::ResolvedCondition& c = config.conditions[static_cast<std::size_t>(index)];
  if (images_only && !runner::looksAtImages(c.tracker.type)) {
    throw util::InputError(file + ": condition " + std::to_string(index) +
                           " has a gaussian tracker; bench --tracker measures the stereo and "
                           "fused ones");
  }
  return c;
}

description::TrackerConfig benchTrackerConfig(const std::string& file, std::optional<int> condition,
                                              const execution::ExecutorRegistry& registry,
                                              bool images_only) {
  return benchCondition(file, condition, {}, registry, images_only).tracker;
}

}  // namespace needlebench::benchmarks
