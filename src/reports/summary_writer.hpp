// The reports of a run as the runner goes: each experiment's summary.{md,csv,json} as soon as it
// ends, then OUT/README.md. runExperiments and mergeShards here are the runner's
// (runner/batch.hpp, runner/merge.hpp) with this writer as their RunReporter.
#pragma once

#include <atomic>
#include <filesystem>
#include <vector>

#include "description/config.hpp"
#include "reports/summary.hpp"
#include "runner/batch.hpp"
#include "runner/merge.hpp"
#include "runner/provenance.hpp"

namespace needlebench::execution {
class ExecutorRegistry;
}  // namespace needlebench::execution

namespace needlebench::reports {

// What is done with each finished (or stopped) batch: summarises batch.records with `metadata`
// (master seed, trials and wall time taken from the batch, the date filled if empty), looking
// measured controls up among `earlier` and in run_dir, and writes batch.dir/summary.*. Merge
// writes through it too, so that its summaries equal an unsharded run's.
ExperimentSummary writeBatchSummaries(const runner::BatchResult& batch, runner::Metadata metadata,
                                      const std::filesystem::path& run_dir,
                                      const std::vector<ExperimentSummary>& earlier);

// The RunReporter that writes the summaries (writeBatchSummaries, controls looked up among the
// experiments reported before) and, at the end, OUT/README.md (writeRunReadme).
class SummaryWriter : public runner::RunReporter {
 public:
  void experimentDone(const runner::BatchResult& batch, const runner::Metadata& metadata,
                      const std::filesystem::path& run_dir) override;
  void runDone(const std::filesystem::path& run_dir) override;
  // In the order reported.
  const std::vector<ExperimentSummary>& summaries() const { return summaries_; }

 private:
  std::vector<ExperimentSummary> summaries_;
};

struct RunResult : runner::RunResult {
  std::vector<ExperimentSummary> summaries;
};

// runner::runExperiments with a SummaryWriter: every experiment's summaries written as soon as
// it ends (also when stopped: marked incomplete), then OUT/README.md. Master seed, trials, jobs
// and wall time of `metadata` are filled per experiment. Measured controls
// (report.control.experiment) are looked up among the experiments of this call, then in
// OUT/<experiment>/summary.json.
RunResult runExperiments(const std::vector<description::ExperimentConfig>& experiments,
                         const runner::TrialRunnerFactory& factory,
                         const runner::BatchOptions& options, const runner::Metadata& metadata,
                         std::atomic<bool>* stop = nullptr);

struct MergeResult : runner::MergeResult {
  std::vector<ExperimentSummary> summaries;  // in the order of the experiment list
};

// runner::mergeShards with a SummaryWriter (the built-in executors without `registry`).
MergeResult mergeShards(const std::filesystem::path& out,
                        const std::vector<std::filesystem::path>& shard_dirs);
MergeResult mergeShards(const std::filesystem::path& out,
                        const std::vector<std::filesystem::path>& shard_dirs,
                        const execution::ExecutorRegistry& registry);

}  // namespace needlebench::reports
