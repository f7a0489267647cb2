// `needlebench bench --tracker N`: accuracy and cost of the stereo (or fused) needle tracker over N
// random held-needle poses from the problem generator.
#pragma once

#include <cstdio>
#include <optional>
#include <string>
#include <vector>

#include "benchmarks/figures.hpp"
#include "execution/registry.hpp"

namespace needlebench::benchmarks {

struct TrackerBenchOptions {
  int poses = 1000;
  // Tracker and scene settings from condition `condition` of this experiment file (its tracker
  // section, stereo or fused, not gaussian, and its scene section); without a condition, the
  // stereo tracker's defaults on the default scene. `settings` (--set SECTION.KEY=VALUE) are
  // applied to that condition (e.g. scene.background=tissue).
  std::string file;
  std::optional<int> condition;
  std::vector<std::string> settings;
  double prior_error = 0.2;  // rad, the prior's perturbation about the grasp point
  std::string dump_dir;      // when set: the first `dump` observations' frames, masks, overlays
  int dump = 8;
};

// The experiment file is read with `registry`'s executor types; the table is printed to `out`.
BenchFigures benchTracker(const TrackerBenchOptions& options,
                          const execution::ExecutorRegistry& registry, std::FILE* out);

}  // namespace needlebench::benchmarks
