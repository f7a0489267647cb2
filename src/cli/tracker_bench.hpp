// `needlebench bench --tracker N`: accuracy and cost of the stereo (or fused) needle tracker over N
// random held-needle poses from the problem generator.
#pragma once

#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "execution/registry.hpp"
#include "experiment/config.hpp"

namespace needlebench::cli {

// A bench's figures for scripts to compare (`bench --json FILE`): one object per run, keys in
// the order they are printed.
using BenchFigures = nlohmann::ordered_json;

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

// The experiment file is read with `registry`'s executor types.
BenchFigures benchTracker(const TrackerBenchOptions& options,
                          const execution::ExecutorRegistry& registry);

// Creates `dir` (and its parents) for a bench's dumps; util::InputError when it cannot.
void makeDumpDirectory(const std::string& dir);

// The tracker section of condition `condition` of `file` (a single experiment); without a
// condition the stereo tracker's defaults. `images_only`: a Gaussian tracker is refused.
experiment::TrackerConfig benchTrackerConfig(const std::string& file, std::optional<int> condition,
                                             const execution::ExecutorRegistry& registry,
                                             bool images_only);

// `needlebench bench --tools N`: tool localization (vision/tool_localization.hpp) against the
// truth at the calibration levels of experiments/physical_snap.yaml (exact, 0.5, 1, 2, 3 mm), N
// random held-needle poses each: the residual tool-tip error after `looks` looks, against the
// uncorrected (calibration) error, and the cost per look. The image knobs and hand-eye error
// from --condition's tracker section when given.
struct ToolBenchOptions {
  int poses = 0;
  std::string file;
  std::optional<int> condition;
  int looks = 1;
  std::string dump_dir;  // when set: the first `dump` looks' frames with the fitted contours
  int dump = 6;
};
BenchFigures benchTools(const ToolBenchOptions& options,
                        const execution::ExecutorRegistry& registry);

}  // namespace needlebench::cli
