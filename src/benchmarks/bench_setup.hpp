// What the tracker and tool benches share: the condition whose tracker and scene they measure,
// and the directory for their frame dumps.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "description/config.hpp"
#include "execution/registry.hpp"

namespace needlebench::benchmarks {

// Creates `dir` (and its parents) for a bench's dumps; util::InputError when it cannot.
void makeDumpDirectory(const std::string& dir);

// The condition whose tracker and scene a bench measures, with `settings` (--set
// SECTION.KEY=VALUE) applied: condition `condition` of `file` (a single experiment, read with
// `registry`'s executor types) when given, else the default condition with a stereo tracker.
// `images_only`: a Gaussian tracker is refused (util::InputError).
description::ResolvedCondition benchCondition(const std::string& file, std::optional<int> condition,
                                              const std::vector<std::string>& settings,
                                              const execution::ExecutorRegistry& registry,
                                              bool images_only);

// benchCondition's tracker section, without settings.
description::TrackerConfig benchTrackerConfig(const std::string& file, std::optional<int> condition,
                                              const execution::ExecutorRegistry& registry,
                                              bool images_only);

}  // namespace needlebench::benchmarks
