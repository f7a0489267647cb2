// `needlebench bench --tracker N`: accuracy and cost of the stereo (or fused) needle tracker over N
// random held-needle poses from the problem generator.
#pragma once

#include <optional>
#include <string>

#include "execution/registry.hpp"

namespace needlebench::cli {

struct TrackerBenchOptions {
  int poses = 1000;
  // Tracker settings from condition `condition` of this experiment file (its tracker section,
  // stereo or fused, not gaussian); without a condition, the stereo tracker's defaults.
  std::string file;
  std::optional<int> condition;
  double prior_error = 0.2;  // rad, the prior's perturbation about the grasp point
  std::string dump_dir;      // when set: the first `dump` observations' frames, masks, overlays
  int dump = 8;
};

// The experiment file is read with `registry`'s executor types.
void benchTracker(const TrackerBenchOptions& options, const execution::ExecutorRegistry& registry);

}  // namespace needlebench::cli
