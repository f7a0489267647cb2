// The experiment document around the condition sections (config.cpp): the top-level keys, the
// conditions, the paper's figures and the report settings, read with the strict reader
// (yaml_reader.hpp) against the document's schema (schema.hpp). Used by the list loader
// (experiment_list.cpp) and the grid (grid.cpp).
#pragma once

#include <string>

#include "description/config.hpp"
#include "description/yaml_reader.hpp"

namespace needlebench::description {

// The experiment of the YAML document `root`, parsed from `text` of `file`.
ExperimentConfig parseExperimentNode(const std::string& file, const std::string& text,
                                     const YAML::Node& root,
                                     const execution::ExecutorRegistry& registry);

// A `paper:` mapping (a condition's, or the figures of a paper point); `default_trials` when it
// gives no `trials`.
PaperFigures parsePaper(const Section& s, int default_trials);

}  // namespace needlebench::description
