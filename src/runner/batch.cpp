#include "runner/batch.hpp"

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <exception>
#include <mutex>
#include <new>
#include <set>
#include <stdexcept>
#include <thread>
#include <utility>

#include "runner/progress.hpp"
#include "runner/run_checks.hpp"
#include "runner/trial_log.hpp"
#include "util/error.hpp"
#include "util/seed.hpp"

namespace needlebench::runner {

TrialRunner::~TrialRunner() = default;

namespace {

using Clock = std::chrono::steady_clock;

double seconds(Clock::duration d) { return std::chrono::duration<double>(d).count(); }

}  // namespace

std::uint64_t seedOf(const description::ExperimentConfig& config, int condition, int trial) {
  return util::trialSeed(config.master_seed, condition, trial);
}

TrialRecord runOneTrial(TrialRunner& runner, const description::ResolvedCondition& condition,
                        int trial_index, std::uint64_t seed, bool* runner_failed) {
  const Clock::time_point start = Clock::now();
  TrialRecord r;
  bool failed = true;
  try {
    r = runner.run(condition, trial_index, seed);
    failed = false;
  } catch (const std::bad_alloc& e) {
    r = TrialRecord{};
    r.outcome = Outcome::kSimulationError;
    r.detail = std::string("out of memory: ") + e.what();
    r.error_kind = "out of memory";
  } catch (const std::exception& e) {
    r = TrialRecord{};
    r.outcome = Outcome::kSimulationError;
    r.detail = std::string("exception: ") + e.what();
    r.error_kind = "exception";
  } catch (...) {
    r = TrialRecord{};
    r.outcome = Outcome::kSimulationError;
    r.detail = "exception: (not a std::exception)";
    r.error_kind = "exception";
  }
  if (runner_failed) *runner_failed = failed;
  r.condition = condition.index;
  r.trial = trial_index;
  r.seed = seed;
  if (r.wall_time <= 0) r.wall_time = seconds(Clock::now() - start);
  return r;
}

BatchResult runBatch(const description::ExperimentConfig& config_in,
                     const TrialRunnerFactory& factory, const BatchOptions& options,
                     std::atomic<bool>* stop) {
  const Clock::time_point start = Clock::now();
  BatchResult result;
  result.config = config_in;
  description::ExperimentConfig& config = result.config;
  description::applyOverrides(config, options.trials_override, options.seed_override);
  if (!factory) throw std::invalid_argument("runBatch: no trial runner factory");
  checkBatchOptions(config, options);
  std::vector<bool> selected(config.conditions.size(), options.only_conditions.empty());
  for (int k : options.only_conditions) selected[static_cast<std::size_t>(k)] = true;

  result.dir = std::filesystem::path(options.out_dir) / config.name;
  std::error_code ec;
  std::filesystem::create_directories(result.dir, ec);
  if (ec) {
    throw util::InputError(result.dir.string() + ": cannot create directory: " + ec.message());
  }
  const std::filesystem::path log_path = result.dir / "trials.jsonl";
  if (!options.resume && std::filesystem::exists(log_path) &&
      std::filesystem::file_size(log_path) > 0) {
    throw util::InputError(log_path.string() +
                           " already holds trials of an earlier run: pass --resume to continue "
                           "it, or choose another --out");
  }
  TrialLog log(log_path);  // locked from here on
  std::vector<TrialRecord> records = readTrials(log_path, config, /*repair=*/true);
  result.resumed = static_cast<int>(records.size());

  std::set<std::pair<int, int>> done;
  for (const TrialRecord& r : records) done.insert({r.condition, r.trial});
  std::vector<std::pair<int, int>> work;
  int selected_total = 0;
  int selected_done = 0;
  const int conditions = static_cast<int>(config.conditions.size());
  for (int k = 0; k < conditions; ++k) {
    if (!selected[static_cast<std::size_t>(k)]) continue;
    for (int i = 0; i < config.trials; ++i) {
      if (options.shard &&
          shardOfTrial(k, i, conditions, options.shard->count) != options.shard->index) {
        continue;
      }
      ++selected_total;
      if (done.count({k, i})) {
        ++selected_done;
      } else {
        work.emplace_back(k, i);
      }
    }
  }

  int jobs =
      options.jobs == 0 ? static_cast<int>(std::thread::hardware_concurrency()) : options.jobs;
  jobs = std::max(1, std::min(jobs, static_cast<int>(work.size())));
  const bool progress = !options.quiet && ::isatty(STDERR_FILENO) == 1;

  std::mutex mutex;  // guards log, records, counters, the progress line and first_error
  std::atomic<std::size_t> next{0};
  std::atomic<bool> abort{false};
  std::exception_ptr first_error;
  int ran = 0;
  ProgressLine progress_line(config.name, selected_total, selected_done, start);
  auto stopRequested = [&] { return abort.load() || (stop != nullptr && stop->load()); };
  auto draw = [&](bool force) { progress_line.draw(ran, force); };

  auto worker = [&] {
    try {
      std::unique_ptr<TrialRunner> runner;
      while (!stopRequested()) {
        const std::size_t w = next.fetch_add(1);
        if (w >= work.size()) break;
        if (!runner) {
          runner = factory();
          if (!runner) throw std::runtime_error("the trial runner factory returned no runner");
        }
        const auto [k, i] = work[w];
        const description::ResolvedCondition& condition =
            config.conditions[static_cast<std::size_t>(k)];
        bool runner_failed = false;
        TrialRecord r = runOneTrial(*runner, condition, i, seedOf(config, k, i), &runner_failed);
        // A runner that threw may hold the failed trial's half-updated state: the worker's next
        // trial gets a new one, as a fresh worker would.
        if (runner_failed) runner.reset();
        const std::string line = trialRecordJson(r, config.name, condition.label);
        std::lock_guard<std::mutex> lock(mutex);
        log.append(line);
        records.push_back(std::move(r));
        ++ran;
        if (progress) draw(false);
      }
    } catch (...) {
      std::lock_guard<std::mutex> lock(mutex);
      if (!first_error) first_error = std::current_exception();
      abort = true;
    }
  };

  if (progress && !work.empty()) draw(true);
  std::vector<std::thread> threads;
  if (!work.empty()) {
    for (int t = 1; t < jobs; ++t) threads.emplace_back(worker);
    worker();  // the calling thread is worker 0
  }
  for (std::thread& t : threads) t.join();
  if (progress && !work.empty()) progress_line.finish(ran);
  if (first_error) std::rethrow_exception(first_error);

  std::sort(records.begin(), records.end(), byConditionTrial);
  result.records = std::move(records);
  result.ran = ran;
  result.pending = selected_total - selected_done - ran;
  result.stopped = result.pending > 0;
  result.wall_time = seconds(Clock::now() - start);
  return result;
}

RunReporter::~RunReporter() = default;

RunResult runExperiments(const std::vector<description::ExperimentConfig>& experiments,
                         const TrialRunnerFactory& factory, const BatchOptions& options,
                         const Metadata& metadata, RunReporter& reporter, std::atomic<bool>* stop) {
  RunResult run;
  const std::filesystem::path out(options.out_dir);
  std::vector<ShardManifest> manifests = prepareRun(out, experiments, options, metadata);
  for (std::size_t e = 0; e < experiments.size(); ++e) {
    if (stop != nullptr && stop->load()) {
      run.stopped = true;
      break;
    }
    BatchResult batch = runBatch(experiments[e], factory, options, stop);
    if (options.shard) {
      manifests.front().experiments[e].wall_time += batch.wall_time;
      writeShardManifest(out, manifests.front());
    } else {
      manifests[e].experiments.front().wall_time += batch.wall_time;
      writeRunManifest(batch.dir, manifests[e]);
    }
    Metadata m = metadata;
    m.jobs = workerCount(options);
    reporter.experimentDone(batch, m, out);
    run.stopped = run.stopped || batch.stopped;
    run.batches.push_back(std::move(batch));
    if (run.stopped) break;
  }
  reporter.runDone(out);
  return run;
}

}  // namespace needlebench::runner
