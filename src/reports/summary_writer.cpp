#include "reports/summary_writer.hpp"

#include <utility>

#include "execution/registry.hpp"
#include "reports/report.hpp"

namespace needlebench::reports {

ExperimentSummary writeBatchSummaries(const runner::BatchResult& batch, runner::Metadata metadata,
                                      const std::filesystem::path& run_dir,
                                      const std::vector<ExperimentSummary>& earlier) {
  metadata.master_seed = batch.config.master_seed;
  metadata.trials = batch.config.trials;
  metadata.wall_time = batch.wall_time;
  if (metadata.date.empty()) metadata.date = runner::utcNow();
  ExperimentSummary summary =
      summarize(batch.config, batch.records, metadata, makeControlLookup(run_dir, earlier));
  writeSummaries(batch.dir, summary);
  return summary;
}

void SummaryWriter::experimentDone(const runner::BatchResult& batch,
                                   const runner::Metadata& metadata,
                                   const std::filesystem::path& run_dir) {
  summaries_.push_back(writeBatchSummaries(batch, metadata, run_dir, summaries_));
}

void SummaryWriter::runDone(const std::filesystem::path& run_dir) {
  writeRunReadme(run_dir, summaries_);
}

RunResult runExperiments(const std::vector<description::ExperimentConfig>& experiments,
                         const runner::TrialRunnerFactory& factory,
                         const runner::BatchOptions& options, const runner::Metadata& metadata,
                         std::atomic<bool>* stop) {
  SummaryWriter writer;
  RunResult result;
  static_cast<runner::RunResult&>(result) =
      runner::runExperiments(experiments, factory, options, metadata, writer, stop);
  result.summaries = writer.summaries();
  return result;
}

MergeResult mergeShards(const std::filesystem::path& out,
                        const std::vector<std::filesystem::path>& shard_dirs) {
  return mergeShards(out, shard_dirs, execution::ExecutorRegistry::builtins());
}

MergeResult mergeShards(const std::filesystem::path& out,
                        const std::vector<std::filesystem::path>& shard_dirs,
                        const execution::ExecutorRegistry& registry) {
  SummaryWriter writer;
  MergeResult result;
  static_cast<runner::MergeResult&>(result) =
      runner::mergeShards(out, shard_dirs, registry, writer);
  result.summaries = writer.summaries();
  return result;
}

}  // namespace needlebench::reports
