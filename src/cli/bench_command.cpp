// `needlebench bench`: the arguments of the benchmarks (src/benchmarks/), which measure and
// print; this writes their figures with the machine's as JSON when asked (--json).
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "benchmarks/figures.hpp"
#include "benchmarks/planning_bench.hpp"
#include "benchmarks/tool_bench.hpp"
#include "benchmarks/tracker_bench.hpp"
#include "benchmarks/trial_bench.hpp"
#include "cli/commands.hpp"
#include "runner/atomic_file.hpp"
#include "util/error.hpp"

namespace needlebench::cli {
namespace {

using benchmarks::BenchFigures;

struct BenchOptions {
  benchmarks::TrialBenchOptions trials;  // the default bench
  int planning_problems = 0;             // > 0: the planning benchmark instead
  // tracker.poses > 0 (--tracker N): the tracker benchmark instead
  benchmarks::TrackerBenchOptions tracker;
  benchmarks::ToolBenchOptions tools;  // tools.poses > 0 (--tools N): tool localization instead
  std::string json_path;               // --json: the figures as JSON too
};

void benchCommand(const BenchOptions& o, const execution::ExecutorRegistry& registry) {
  if (!o.json_path.empty()) {
    // Refused before minutes of measuring, not after.
    const std::filesystem::path dir = std::filesystem::absolute(o.json_path).parent_path();
    if (!std::filesystem::is_directory(dir)) {
      throw util::InputError("--json " + o.json_path + ": no directory " + dir.string());
    }
  }
  BenchFigures figures;
  if (o.tools.poses > 0) {
    benchmarks::ToolBenchOptions tools = o.tools;
    tools.file = o.trials.file;
    tools.condition = o.tracker.condition;
    figures = benchmarks::benchTools(tools, registry, stdout);
  } else if (o.tracker.poses > 0) {
    benchmarks::TrackerBenchOptions tracker = o.tracker;
    tracker.file = o.trials.file;
    tracker.settings = o.trials.settings;
    figures = benchmarks::benchTracker(tracker, registry, stdout);
  } else if (o.planning_problems > 0) {
    figures = benchmarks::benchPlanning(o.planning_problems, stdout);
  } else {
    figures = benchmarks::benchTrials(o.trials, registry, stdout);
  }
  if (o.json_path.empty()) return;
  figures["machine"] = benchmarks::machineFigures();
  runner::writeFileAtomic(
      o.json_path, figures.dump(2, ' ', false, nlohmann::json::error_handler_t::replace) + "\n");
}

}  // namespace

void addBenchCommand(CLI::App& app, const execution::ExecutorRegistry& registry) {
  auto* cmd = app.add_subcommand(
      "bench", "Measure step rate, trial throughput (1 and 2 threads) and time split");
  auto o = std::make_shared<BenchOptions>();
  o->trials.file = std::string(NB_SOURCE_DIR) + "/experiments/smoke.yaml";
  o->trials.reference_scene =
      std::string(NB_SOURCE_DIR) + "/models/reference/dual_psm_scene_2026-12-23.xml";
  cmd->add_option("--seconds", o->trials.seconds, "Wall seconds of the physics step measurement")
      ->capture_default_str();
  cmd->add_option("--experiment,--file,-f", o->trials.file, "Experiment YAML for the trial timings")
      ->capture_default_str();
  cmd->add_option("--trials", o->trials.trials,
                  "Trials per condition (jobs=1 and jobs=2 each run them)")
      ->capture_default_str();
  cmd->add_option("--set", o->trials.settings, "SECTION.KEY=VALUE, as for run");
  cmd->add_option("--reference-scene", o->trials.reference_scene,
                  "MJCF scene stepped passively alongside, as the step's yardstick ('' for none)")
      ->capture_default_str();
  cmd->add_option("--json", o->json_path,
                  "Also write the figures to this file as JSON (for scripts to compare runs)");
  cmd->add_option("--planning", o->planning_problems,
                  "Instead: plan this many random problems on the real scene and report times");
  o->tracker.poses = 0;
  cmd->add_option("--tracker", o->tracker.poses,
                  "Instead: the stereo needle tracker (or --condition's stereo or fused one) on "
                  "this many random held-needle poses (accuracy against the truth, lost rate, "
                  "cost per observation)");
  cmd->add_option("--condition", o->tracker.condition,
                  "With --tracker: the tracker and scene settings of this condition of "
                  "--experiment (--set applies to them); with --tools: its tracker settings");
  o->tools.poses = 0;
  cmd->add_option("--tools", o->tools.poses,
                  "Instead: tool localization on this many random held-needle poses at each "
                  "calibration level of experiments/physical_snap.yaml (residual tool-tip error "
                  "against the truth, cost per look)");
  cmd->add_option("--tools-looks", o->tools.looks, "With --tools: looks per pose, the last counted")
      ->capture_default_str();
  cmd->add_option("--tools-dump", o->tools.dump_dir,
                  "With --tools: write the first looks' frames with the fitted contours here");
  cmd->add_option("--tracker-prior-error", o->tracker.prior_error,
                  "With --tracker: the prior's error, a perturbation about the grasp point (rad)")
      ->capture_default_str();
  cmd->add_option("--tracker-dump", o->tracker.dump_dir,
                  "With --tracker: write the first observations' frames, masks and contours here");
  cmd->callback([o, &registry] { benchCommand(*o, registry); });
}

}  // namespace needlebench::cli
