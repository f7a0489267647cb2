// `grid:` and `paper_points:` of an experiment file: the conditions as the Cartesian product of
// lists of values of condition keys, first key varying slowest, each cell applied like a
// condition's overrides (so each value is checked as that key written in a condition).
#pragma once

#include <string>
#include <vector>

#include "description/config.hpp"
#include "description/yaml_reader.hpp"

namespace needlebench::description {

// A key of `grid:` ("section.key") and its list of values.
struct GridKey {
  std::string section;
  std::string key;
  YAML::Node values;  // a non-empty sequence

  std::string name() const { return section + "." + key; }
};

// Reads `grid:` of the document `top` and checks every value as the same key written in a
// condition on top of `base`; a bad value is named by its list index ("grid.a.b[1]") and
// points at its own line and column. At most kMaxConditions cells.
std::vector<GridKey> readGridKeys(const Section& top, const ConditionSettings& base,
                                  const execution::ExecutorRegistry& registry);

// The conditions of a grid, first key varying slowest, labelled "a.b=v, c.d=w".
std::vector<ResolvedCondition> expandGrid(const Section& top, const std::vector<GridKey>& keys,
                                          const ConditionSettings& base,
                                          const execution::ExecutorRegistry& registry);

// `paper_points:` of `top`: the paper's figures attached to cells of config.conditions.
void readPaperPoints(const Section& top, const std::vector<GridKey>& keys,
                     ExperimentConfig& config);

// The axes of the grid as the summary names them (key and values as written).
std::vector<GridAxis> gridAxes(const std::vector<GridKey>& keys);

}  // namespace needlebench::description
