// `needlebench check-results`: no committed result older than its physics. Every summary.json
// under a results directory must carry the physics fingerprint that this binary computes for the
// experiment it names (its `experiment.source`, read again from the checkout, with the run's
// `metadata.settings` applied): condition by condition and for the experiment. A summary without
// a fingerprint (written before they were recorded), naming a file that no longer loads or whose
// conditions changed, or with another fingerprint, is stale. Then the physics code: a summary
// records sim::physicsCodeHash (`experiment.physics_code`); one of other code is stale too (the
// hold rules, closure or integrator changed since), and one without it, whose scene fingerprint
// matches, predates the code hash (every result written before it was recorded): told apart,
// not failed, since nothing says its code differs.
//
// Unless it is kept as a historical record: a README.md in the summary's directory or in one of
// its parents below the results directory (results/README.md itself does not count) holding a
// line that starts with "Historical record:" followed by the reason it is kept, e.g.
//   Historical record: welded grasps (issue 9), kept to compare with the contact grasps.
// A marker without a reason does not count.
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace needlebench::execution {
class ExecutorRegistry;
}  // namespace needlebench::execution

namespace needlebench::reports {

inline constexpr const char* kHistoricalMarker = "Historical record:";

// The reason after the marker on the first line of `readme_text` that starts with it (leading
// spaces, '>' and '-' allowed), trimmed; nullopt when no line has the marker with a reason.
std::optional<std::string> historicalRecordReason(const std::string& readme_text);

struct ResultStatus {
  enum class State { kFresh, kPredatesCode, kHistorical, kStale };
  std::filesystem::path dir;  // the experiment's result directory (holding summary.json)
  State state = State::kStale;
  // fresh: the fingerprint and code hash; predates: the fingerprint; historical: the reason;
  // stale: why
  std::string detail;
};

// Every summary.json below `results_dir`, sorted by path. Relative sources are read relative to
// `root` (the checkout). Throws util::InputError when results_dir holds no summary at all.
std::vector<ResultStatus> checkResults(const std::filesystem::path& results_dir,
                                       const std::filesystem::path& root,
                                       const execution::ExecutorRegistry& registry);

}  // namespace needlebench::reports
