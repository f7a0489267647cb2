// `needlebench run` (batch Monte Carlo, whole or one shard), `needlebench merge` (shards into one
// run directory) and `needlebench trial` (one trial, with its event log).
#include <pthread.h>
#include <signal.h>

#include <algorithm>
#include <atomic>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <thread>

#include "cli/commands.hpp"
#include "cli/frame_recorder.hpp"
#include "description/config.hpp"
#include "reports/report.hpp"
#include "reports/summary_writer.hpp"
#include "runner/batch.hpp"
#include "runner/merge.hpp"
#include "runner/trial.hpp"
#include "util/error.hpp"

namespace needlebench::cli {
namespace {

// Ctrl-C sets `stop` (owned by the caller) from a thread that waits for the signal, so no
// signal handler and no global flag are needed. Workers finish their current trial.
class InterruptWatch {
 public:
  explicit InterruptWatch(std::atomic<bool>& stop) {
    sigset_t set;
    sigemptyset(&set);
    sigaddset(&set, SIGINT);
    sigaddset(&set, SIGTERM);
    sigaddset(&set, SIGUSR1);                   // our own wake-up when the run ends
    pthread_sigmask(SIG_BLOCK, &set, nullptr);  // inherited by every thread started later
    waiter_ = std::thread([set, &stop] {
      int sig = 0;
      sigwait(&set, &sig);
      if (sig == SIGINT || sig == SIGTERM) {
        std::fprintf(stderr, "\nneedlebench: stopping after the running trials...\n");
        stop = true;
      }
    });
  }
  ~InterruptWatch() {
    pthread_kill(waiter_.native_handle(), SIGUSR1);
    waiter_.join();
  }

 private:
  std::thread waiter_;
};

struct RunOptions {
  std::string file;
  std::vector<std::string> settings;  // --set SECTION.KEY=VALUE
  std::string out = "out/run";
  std::optional<std::string> shard;  // "K/N"
  bool validate = false;             // check only (validateRun), no trial
  runner::BatchOptions batch;        // the command line fills the rest directly
};

void runCommand(RunOptions o, const execution::ExecutorRegistry& registry) {
  if (o.shard) o.batch.shard = runner::parseShardSpec(*o.shard);
  auto experiments = description::loadExperimentList(o.file, registry);
  for (auto& e : experiments) {
    for (const auto& s : o.settings) description::applySetting(e, s, registry);
  }
  o.batch.out_dir = o.out;
  o.batch.registry = &registry;
  const runner::BatchOptions& batch = o.batch;
  runner::Metadata metadata = runner::collectMetadata();
  metadata.settings = o.settings;
  if (o.validate) {
    // Everything run checks before its first trial; nothing written, no trial run.
    runner::validateRun(experiments, batch, metadata);
    int conditions = 0;
    long long trials = 0;
    for (auto e : experiments) {
      description::applyOverrides(e, batch.trials_override, batch.seed_override);
      const int c = static_cast<int>(e.conditions.size());
      conditions += c;
      for (int k = 0; k < c; ++k) {
        if (!batch.only_conditions.empty() &&
            std::find(batch.only_conditions.begin(), batch.only_conditions.end(), k) ==
                batch.only_conditions.end()) {
          continue;
        }
        for (int i = 0; i < e.trials; ++i) {
          if (!batch.shard ||
              runner::shardOfTrial(k, i, c, batch.shard->count) == batch.shard->index) {
            ++trials;
          }
        }
      }
    }
    std::cout << o.file << ": valid: " << experiments.size() << " experiments, " << conditions
              << " conditions, " << trials << " trials to run"
              << (batch.shard ? " in shard " + runner::shardText(*batch.shard) : "")
              << (batch.resume ? " (before --resume skips the finished ones)" : "") << "\n";
    return;
  }
  std::atomic<bool> stop{false};
  reports::RunResult result;
  {
    InterruptWatch watch(stop);
    result = reports::runExperiments(
        experiments, [&registry] { return std::make_unique<runner::PhysicsTrialRunner>(registry); },
        batch, metadata, &stop);
  }
  for (const auto& summary : result.summaries) {
    std::cout << reports::markdownSummary(summary) << "\n";
  }
  std::cout << "Results in " << o.out
            << " (README.md, <experiment>/summary.{md,csv,json}, trials.jsonl)\n";
  if (result.stopped) {
    std::cerr << "needlebench: stopped; run again with --resume to finish\n";
    throw Interrupted();
  }
}

struct MergeOptions {
  std::string out;
  std::vector<std::string> shard_dirs;
};

void mergeCommand(const MergeOptions& o, const execution::ExecutorRegistry& registry) {
  const std::vector<std::filesystem::path> dirs(o.shard_dirs.begin(), o.shard_dirs.end());
  const reports::MergeResult result = reports::mergeShards(o.out, dirs, registry);
  for (const std::string& warning : result.warnings) {
    std::cerr << "needlebench merge: warning: " << warning << "\n";
  }
  for (const auto& summary : result.summaries) {
    std::cout << reports::markdownSummary(summary) << "\n";
  }
  std::cout << "Merged " << result.shards << " shards (" << result.trials << " trials) into "
            << o.out << " (README.md, <experiment>/summary.{md,csv,json}, trials.jsonl)\n";
}

struct TrialOptions {
  std::string file;
  std::string experiment_name;
  int condition = 0;
  int trial = 0;
  std::optional<std::uint64_t> seed;
  std::vector<std::string> settings;
  std::string frames_dir;
  double frames_every_ms = 100.0;
  std::string camera = "endo_left";
};

void trialCommand(const TrialOptions& o, const execution::ExecutorRegistry& registry) {
  auto experiments = description::loadExperimentList(o.file, registry);
  const description::ExperimentConfig* config = &experiments.front();
  if (!o.experiment_name.empty()) {
    config = nullptr;
    for (const auto& e : experiments) {
      if (e.name == o.experiment_name) config = &e;
    }
    if (!config)
      throw util::InputError(o.file + ": no experiment named '" + o.experiment_name + "'");
  } else if (experiments.size() > 1) {
    throw util::InputError(o.file + ": holds several experiments; choose one with --experiment");
  }
  if (o.condition < 0 || o.condition >= static_cast<int>(config->conditions.size())) {
    throw util::InputError("--condition " + std::to_string(o.condition) + ": " + config->source +
                           " has " + std::to_string(config->conditions.size()) + " conditions");
  }
  if (o.trial < 0) throw util::InputError("--trial must be >= 0");
  description::ExperimentConfig cfg = *config;
  description::applyOverrides(cfg, std::nullopt, o.seed);
  for (const auto& s : o.settings) description::applySetting(cfg, s, registry);
  const auto& condition = cfg.conditions[static_cast<std::size_t>(o.condition)];
  const std::uint64_t seed = runner::seedOf(cfg, o.condition, o.trial);
  runner::PhysicsTrialRunner runner(registry);
  runner::TrialTrace trace;
  std::unique_ptr<FrameRecorder> recorder;
  runner::TrialObserver observer;
  if (!o.frames_dir.empty()) {
    recorder = std::make_unique<FrameRecorder>(o.frames_dir, o.camera, o.frames_every_ms / 1e3);
    observer = recorder->observer();
  }
  const runner::TrialRecord rec =
      runner.runTraced(condition, o.trial, seed, &trace, recorder ? &observer : nullptr);
  if (recorder) recorder->finish();
  std::printf("experiment %s, condition %d (%s), trial %d, seed %llu\n", cfg.name.c_str(),
              o.condition, condition.label.c_str(), o.trial, static_cast<unsigned long long>(seed));
  std::printf("problem: %s\n", trace.problem.c_str());
  for (std::size_t i = 0; i < trace.plan.states.size(); ++i) {
    const auto& s = trace.plan.states[i];
    std::printf(
        "  state %zu: PSM%d grasp %d%s\n", i, s.arm + 1, s.grasp,
        i + 1 < trace.plan.states.size()
            ? (std::string(" --") + planning::toString(trace.plan.primitives[i]) + "-->").c_str()
            : "");
  }
  for (const auto& e : trace.events) std::printf("[%7.3f s] %s\n", e.time, e.text.c_str());
  std::printf("outcome: %c (%s)%s%s\n", runner::outcomeCode(rec.outcome),
              runner::outcomeName(rec.outcome), rec.detail.empty() ? "" : ": ", rec.detail.c_str());
  std::printf("final needle error %.2f mm / %.3f rad, grasp error %.2f mm / %.3f rad\n",
              1e3 * rec.final_position_error, rec.final_rotation_error,
              1e3 * rec.grasp_position_error, rec.grasp_rotation_error);
  std::printf(
      "handoffs %d, perturbations %d, corrections %d, simulated %.1f s, wall %.2f s, "
      "planning %.1f ms, replanning %.1f ms\n",
      rec.handoffs, rec.perturbations, rec.corrections, rec.sim_time, rec.wall_time,
      1e3 * rec.planning_time, 1e3 * rec.replanning_time);
  if (recorder) std::printf("frames: %s\n", recorder->summary().c_str());
}

}  // namespace

void addRunCommand(CLI::App& app, const execution::ExecutorRegistry& registry) {
  auto* cmd = app.add_subcommand("run", "Run experiments (batch Monte Carlo) and write tables");
  auto o = std::make_shared<RunOptions>();
  cmd->add_option("file", o->file, "Experiment YAML (or a list file with include:)")->required();
  o->batch.jobs = 0;
  cmd->add_option("--jobs,-j", o->batch.jobs, "Worker threads (0: one per core)")
      ->capture_default_str();
  cmd->add_option("--trials", o->batch.trials_override,
                  "Trials per condition (overrides the file)");
  cmd->add_option("--seed", o->batch.seed_override, "Master seed (overrides the file)");
  cmd->add_option("--out", o->out, "Run directory")->capture_default_str();
  cmd->add_flag("--resume", o->batch.resume, "Continue an interrupted run in --out");
  cmd->add_flag("--quiet,-q", o->batch.quiet, "No progress line");
  cmd->add_option("--condition", o->batch.only_conditions, "Only these condition indices");
  cmd->add_option("--set", o->settings,
                  "SECTION.KEY=VALUE for every condition, e.g. simulation.timestep=0.001");
  cmd->add_option("--shard", o->shard,
                  "Only shard K of N (K/N, 0 <= K < N); join the shards with needlebench merge");
  cmd->add_flag("--validate", o->validate,
                "Only check: load, expand, apply --set/--trials/--seed/--shard/--condition and "
                "check --out as the run would, then exit 0 (valid) or 2; writes nothing");
  cmd->callback([o, &registry] { runCommand(*o, registry); });
}

void addMergeCommand(CLI::App& app, const execution::ExecutorRegistry& registry) {
  auto* cmd = app.add_subcommand(
      "merge", "Join shard directories (run --shard K/N --out DIR) into one run directory");
  auto o = std::make_shared<MergeOptions>();
  cmd->add_option("out", o->out, "Merged run directory (written whole, never partially)")
      ->required();
  cmd->add_option("shard_dirs", o->shard_dirs, "Every shard's --out directory")->required();
  cmd->callback([o, &registry] { mergeCommand(*o, registry); });
}

void addTrialCommand(CLI::App& app, const execution::ExecutorRegistry& registry) {
  auto* cmd = app.add_subcommand("trial", "Run one trial and print its event log and outcome");
  auto o = std::make_shared<TrialOptions>();
  cmd->add_option("--experiment-file,--file,-f", o->file, "Experiment YAML")->required();
  cmd->add_option("--experiment", o->experiment_name, "Experiment name within a list file");
  cmd->add_option("--condition", o->condition, "Condition index")->capture_default_str();
  cmd->add_option("--trial", o->trial, "Trial index")->capture_default_str();
  cmd->add_option("--seed", o->seed, "Master seed (overrides the file)");
  cmd->add_option("--frames", o->frames_dir, "Write endoscope frames (PNG) and an MP4 here");
  cmd->add_option("--frames-every", o->frames_every_ms, "Milliseconds of simulated time per frame")
      ->capture_default_str();
  cmd->add_option("--camera", o->camera, "Camera for frames")->capture_default_str();
  cmd->add_option("--set", o->settings, "SECTION.KEY=VALUE, as for run");
  cmd->callback([o, &registry] { trialCommand(*o, registry); });
}

}  // namespace needlebench::cli
