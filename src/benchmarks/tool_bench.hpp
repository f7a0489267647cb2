// `needlebench bench --tools N`: tool localization (vision/tool_localization.hpp) against the
// truth at the calibration levels of experiments/physical_snap.yaml (exact, 0.5, 1, 2, 3 mm), N
// random held-needle poses each: the residual tool-tip error after `looks` looks, against the
// uncorrected (calibration) error, and the cost per look.
#pragma once

#include <cstdio>
#include <optional>
#include <string>

#include "benchmarks/figures.hpp"
#include "execution/registry.hpp"

namespace needlebench::benchmarks {

// The image knobs and hand-eye error from condition `condition` of `file`'s tracker section
// when given (benchTrackerConfig).
struct ToolBenchOptions {
  int poses = 0;
  std::string file;
  std::optional<int> condition;
  int looks = 1;
  std::string dump_dir;  // when set: the first `dump` looks' frames with the fitted contours
  int dump = 6;
};
// The table is printed to `out`, a row as each level is done.
BenchFigures benchTools(const ToolBenchOptions& options,
                        const execution::ExecutorRegistry& registry, std::FILE* out);

}  // namespace needlebench::benchmarks
