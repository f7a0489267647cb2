#include "reports/report.hpp"

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <string>
#include <system_error>
#include <vector>

#include "runner/atomic_file.hpp"

namespace needlebench::reports {

void writeSummaries(const std::filesystem::path& experiment_dir, const ExperimentSummary& summary) {
  std::filesystem::create_directories(experiment_dir);
  runner::writeFileAtomic(experiment_dir / "summary.md", markdownSummary(summary));
  runner::writeFileAtomic(experiment_dir / "summary.csv", csvSummary(summary));
  runner::writeFileAtomic(experiment_dir / "summary.json", jsonSummary(summary));
}

void writeRunReadme(const std::filesystem::path& run_dir,
                    const std::vector<ExperimentSummary>& summaries) {
  std::set<std::string> names;
  for (const ExperimentSummary& s : summaries) names.insert(s.name);
  std::vector<std::filesystem::path> others;
  std::error_code ec;
  for (const auto& entry : std::filesystem::directory_iterator(run_dir, ec)) {
    const std::filesystem::path md = entry.path() / "summary.md";
    if (entry.is_directory() && !names.count(entry.path().filename().string()) &&
        std::filesystem::exists(md)) {
      others.push_back(md);
    }
  }
  std::sort(others.begin(), others.end());
  std::vector<std::string> tables;
  for (const auto& md : others) {
    std::ifstream in(md);
    std::ostringstream text;
    text << in.rdbuf();
    tables.push_back(text.str());
  }
  std::filesystem::create_directories(run_dir);
  runner::writeFileAtomic(run_dir / "README.md", runReadme(summaries, tables));
}

}  // namespace needlebench::reports
