// Success-rate tables of one experiment, shaped like the paper's Tables I-III, from its summary
// (summary.hpp): written as Markdown (markdown.cpp), CSV (csv.cpp) and JSON (json.cpp) to
// OUT/<experiment>/summary.{md,csv,json}; OUT/README.md gathers all experiments (report.cpp
// writes the files).
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "description/config.hpp"
#include "reports/summary.hpp"

namespace needlebench::reports {

// "13 (2 F, 5 I)": successes, then the nonzero failure classes in order F, I, M, D, T, E;
// "20" alone without failures.
std::string successesCell(int successes, const description::FailureCounts& failures);

// Writers.
std::string markdownSummary(const ExperimentSummary& summary);  // heading, table, notes
std::string csvSummary(const ExperimentSummary& summary);
std::string jsonSummary(const ExperimentSummary& summary);  // pretty-printed
std::string runReadme(const std::vector<ExperimentSummary>& summaries,
                      const std::vector<std::string>& other_tables);

// experiment_dir/summary.{md,csv,json}.
void writeSummaries(const std::filesystem::path& experiment_dir, const ExperimentSummary& summary);

// run_dir/README.md with the tables of `summaries`, followed by those of other experiments
// already in run_dir (their summary.md).
void writeRunReadme(const std::filesystem::path& run_dir,
                    const std::vector<ExperimentSummary>& summaries);

}  // namespace needlebench::reports
