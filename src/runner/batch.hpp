// The Monte Carlo batch runner: runs every (condition, trial) of an experiment on worker threads,
// appends one JSON line per finished trial (on disk, fdatasync, before the next), resumes killed
// runs, and stops cleanly.
//
// Layout of a run directory OUT (BatchOptions::out_dir):
//   OUT/<experiment name>/trials.jsonl   one JSON object per finished trial, append-only
//   OUT/<experiment name>/summary.md     the experiment's table (also .csv, .json)
//   OUT/README.md                        every experiment's table
//   OUT/plots/*.png                      scripts/plot OUT
//   OUT/shard.json                       with BatchOptions::shard (runner/shard.hpp)
//   OUT/<experiment name>/manifest.json  without it: what ran (runner/shard.hpp)
//
// A line of trials.jsonl holds every TrialRecord field plus the experiment name, the condition's
// label and the outcome code and name:
//   {"experiment":"exp2_perturbation","condition":0,"label":"0.2 ± 0.01","trial":3,
//    "seed":123...,"outcome":"F","outcome_name":"correction failed","detail":"...",
//    "final_position_error":...,"final_rotation_error":...,"grasp_position_error":...,
//    "grasp_rotation_error":...,"handoffs":3,"perturbations":2,"corrections":2,"sim_time":...,
//    "wall_time":...,"planning_time":...,"replanning_time":...}
// and, on an E line from a simulation error only, "error":{"kind":"bad qacc","dof":19,
// "joint":"needle_free"} and "events":[{"t":...,"text":"..."},...] (TrialRecord).
#pragma once

#include <atomic>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "description/config.hpp"
#include "runner/outcome.hpp"
#include "runner/provenance.hpp"
#include "runner/shard.hpp"
#include "runner/trial_log.hpp"

namespace needlebench::execution {
class ExecutorRegistry;
}  // namespace needlebench::execution

namespace needlebench::runner {

// Runs one trial. One instance per worker thread, used by that thread only, so an implementation
// may keep mutable state (its own MuJoCo model copy, scratch buffers) without locking. The result
// must depend only on (condition, trial_index, seed), never on what the instance ran before.
class TrialRunner {
 public:
  virtual ~TrialRunner();
  virtual TrialRecord run(const description::ResolvedCondition& condition, int trial_index,
                          std::uint64_t seed) = 0;
};

// Called once in each worker thread, before its first trial.
using TrialRunnerFactory = std::function<std::unique_ptr<TrialRunner>()>;

struct BatchOptions {
  int jobs = 1;         // worker threads; 0 = one per hardware thread
  std::string out_dir;  // run directory; the experiment writes to out_dir/<name>/
  bool resume = false;  // continue an earlier run in the same directory
  bool quiet = false;   // no progress line
  std::optional<int> trials_override;
  std::optional<std::uint64_t> seed_override;
  // Empty = all; 0-based indices. runExperiments applies it to every experiment of the list, so
  // it is meant for single-experiment files.
  std::vector<int> only_conditions;
  // Only the trials of this shard (runner/shard.hpp); runExperiments also writes and checks
  // OUT/shard.json.
  std::optional<ShardSpec> shard;
  // The registry that names the experiments' executor types, for the manifests' executor files
  // (null: the built-ins). It must outlive the call.
  const execution::ExecutorRegistry* registry = nullptr;
};

struct BatchResult {
  description::ExperimentConfig config;  // with the overrides applied
  std::filesystem::path dir;             // out_dir/<name>
  std::vector<TrialRecord> records;      // every finished trial (earlier runs too), sorted
  int resumed = 0;                       // trials found finished in trials.jsonl
  int ran = 0;                           // trials run by this call
  int pending = 0;                       // selected trials still missing (stopped early)
  bool stopped = false;                  // the stop flag ended the run before all trials ran
  double wall_time = 0;                  // s, this call
};

// Runs (or resumes) one experiment. Trial i of condition k gets the seed
// util::trialSeed(master_seed, k, i); results are identical for any number of jobs. Throws
// util::InputError for unusable options or an existing trials.jsonl (without resume) or one
// written by a different experiment or seed (with resume). When `stop` becomes true, workers
// finish their current trial and return. Exceptions from TrialRunner::run become outcome E;
// a runner that threw is replaced by a new one from the factory before the worker's next trial;
// exceptions from the factory or from writing the file end the run and are rethrown.
BatchResult runBatch(const description::ExperimentConfig& config, const TrialRunnerFactory& factory,
                     const BatchOptions& options, std::atomic<bool>* stop = nullptr);

// Runs one trial with the runner, turning an exception into outcome E (message in detail, kind
// "out of memory" for std::bad_alloc, "exception" otherwise) and filling condition, trial and
// seed. Also what re-running a single trial from its index uses. `runner_failed` (when given) is
// set when the runner threw: runBatch then replaces that worker's runner.
TrialRecord runOneTrial(TrialRunner& runner, const description::ResolvedCondition& condition,
                        int trial_index, std::uint64_t seed, bool* runner_failed = nullptr);

// The seed of trial `trial` of condition `condition` under the configuration's master seed.
std::uint64_t seedOf(const description::ExperimentConfig& config, int condition, int trial);

// What a run writes besides its trials and manifests, told as it goes: the reports (the
// summaries and OUT/README.md, reports::SummaryWriter). runExperiments and mergeShards call it.
class RunReporter {
 public:
  virtual ~RunReporter();
  // After each experiment of the run in run_dir, finished or stopped, in the list's order.
  // `metadata` is the run's (jobs filled; master seed, trials and wall time are the batch's).
  virtual void experimentDone(const BatchResult& batch, const Metadata& metadata,
                              const std::filesystem::path& run_dir) = 0;
  // After the last experiment (or the stop).
  virtual void runDone(const std::filesystem::path& run_dir) = 0;
};

struct RunResult {
  std::vector<BatchResult> batches;
  bool stopped = false;
};

// Runs every experiment of a list into options.out_dir, telling `reporter` about each experiment
// as soon as it ends (also when stopped) and then about the run's end (reports::runExperiments
// writes the summaries and OUT/README.md so). `metadata` supplies the versions.
//
// With options.shard, OUT/shard.json is written before the first trial (and its wall times
// updated after each experiment); a directory holding another shard or run, or an unsharded run's
// trials, is refused (util::InputError) before anything is written. Without options.shard, a
// shard's directory is refused, and each experiment's OUT/<name>/manifest.json is checked and
// written the same way: --resume refuses (util::InputError, one line naming the difference) a
// run of another experiment text, --set, seed, physics fingerprint, executor file, git revision,
// source state or library version, and trials without a manifest.
RunResult runExperiments(const std::vector<description::ExperimentConfig>& experiments,
                         const TrialRunnerFactory& factory, const BatchOptions& options,
                         const Metadata& metadata, RunReporter& reporter,
                         std::atomic<bool>* stop = nullptr);

// A directory that can be made or written: `dir`, or the first of its ancestors that exists, is
// a writable directory. Otherwise util::InputError "WHAT: PATH exists and is not a directory"
// (or "is not writable"), before anything is written.
void checkOutputDirectory(const std::filesystem::path& dir, const std::string& what);

// Everything runExperiments checks before its first trial, with nothing written and no trial
// run (`needlebench run --validate`): OUT (or its first existing ancestor) is a directory;
// --trials, --seed, --jobs and --condition against every experiment; and OUT against the run as
// above (another shard or run, --resume's manifests, and the trials a --resume would read: a
// corrupt record, or one of another experiment, label or seed). Throws util::InputError.
// runExperiments makes these checks for every experiment before it writes anything.
void validateRun(const std::vector<description::ExperimentConfig>& experiments,
                 const BatchOptions& options, const Metadata& metadata);

}  // namespace needlebench::runner
