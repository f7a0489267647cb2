// `needlebench bench`: a measurement of this machine, not a test. Physics step rate, trial
// throughput at one and two worker threads, and where a trial's wall time goes.
#include <stdlib.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <memory>
#include <string>
#include <system_error>
#include <thread>
#include <vector>

#include <mujoco/mujoco.h>

#include "cli/commands.hpp"
#include "cli/tracker_bench.hpp"
#include "experiment/batch.hpp"
#include "experiment/config.hpp"
#include "experiment/report.hpp"
#include "experiment/trial.hpp"
#include "grasp/grasp_set.hpp"
#include "motion/handoff.hpp"
#include "motion/primitives.hpp"
#include "motion/scene_validity.hpp"
#include "planning/planner.hpp"
#include "sim/grip.hpp"
#include "sim/implicit_step.hpp"
#include "sim/world.hpp"
#include "util/build_info.hpp"
#include "util/error.hpp"
#include "util/hash.hpp"
#include "util/seed.hpp"
#include "util/timing.hpp"

namespace needlebench::cli {
namespace {

struct BenchOptions {
  double seconds = 3.0;
  std::string file = std::string(NB_SOURCE_DIR) + "/experiments/smoke.yaml";
  int trials = 3;               // per condition: ~1 minute for the smoke experiment on two cores
  int planning_problems = 0;    // > 0: the planning benchmark instead
  TrackerBenchOptions tracker;  // tracker.poses > 0 (--tracker N): the tracker benchmark instead
  ToolBenchOptions tools;       // tools.poses > 0 (--tools N): tool localization instead
  std::vector<std::string> settings;  // --set SECTION.KEY=VALUE
  std::string json_path;              // --json: the figures as JSON too
};

// A fresh directory under the system temp dir, removed with its contents at scope exit.
class TempDir {
 public:
  TempDir() {
    std::string pattern =
        (std::filesystem::temp_directory_path() / "needlebench-bench-XXXXXX").string();
    if (!mkdtemp(pattern.data())) throw std::runtime_error(pattern + ": cannot create");
    path_ = pattern;
  }
  ~TempDir() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
};

struct StepRate {
  // CPU seconds per step, medians over chunks of steps:
  double step_s = 0;        // bare physics step (sim::ImplicitStepper, as trials step)
  double mj_step_s = 0;     // mj_step on the same states (MuJoCo's own, for comparison)
  double world_step_s = 0;  // World::step (controls, gravity compensation, health check)
  double contacts = 0;      // mean contacts during the bare steps
  long steps = 0;
  double wall = 0;
  bool still_held = false;
  double setup_s = 0;  // scene compile, arm setup, D_grasp and validity, as a trial's first use
};

// The condition's scene with the needle held by one arm (the start state of a drawn problem), the
// other arm parked: the load of a transfer segment without its motion. Costs in thread CPU time.
StepRate measureStepRate(const experiment::ResolvedCondition& c, double seconds) {
  const auto t0 = util::WallClock::now();
  const experiment::ConditionScene setup(c);
  const auto& scene = setup.scene;
  const motion::ArmSetup& arms = setup.arms;
  const grasp::GraspSet& grasps = setup.grasps;
  const motion::SceneValidity& validity = *setup.validity;
  const double setup_s = util::secondsSince(t0);
  util::Rng rng = util::makeStream(1, "problem");
  const auto problem =
      planning::generateProblem(validity, c.planner, rng);
  if (!problem) throw std::runtime_error("bench: no valid start state drawn");
  sim::World world(scene);
  std::string why;
  const grasp::ClosureSettings closure = experiment::closureSettingsFor(c.grasp);
  if (!motion::placeHeldNeedle(world, arms, grasps, closure, problem->start.arm,
                               grasps[problem->start.grasp], problem->start.needle, &why)) {
    throw std::runtime_error("bench: start state not placeable: " + why);
  }
  world.step(static_cast<int>(0.2 / world.timestep()));  // settle the grip: steady contacts

  StepRate r;
  r.setup_s = setup_s;
  // World::step, the bare stepper and mj_step in alternating chunks, so that load from other
  // processes falls on all alike; each cost is the median over the chunks, so that a burst of
  // load during a few chunks does not move it. World::step leaves ctrl and the gravity
  // compensation in place for the bare chunks that follow.
  constexpr int kChunk = 200;
  mjModel* m = world.model();
  mjData* d = world.data();
  sim::ImplicitStepper stepper(m);
  long contacts = 0;
  std::vector<double> world_cpu, step_cpu, mj_step_cpu;
  const auto start = util::WallClock::now();
  while (util::secondsSince(start) < seconds) {
    double t = util::threadCpuSeconds();
    world.step(kChunk);
    world_cpu.push_back(util::threadCpuSeconds() - t);
    t = util::threadCpuSeconds();
    for (int i = 0; i < kChunk; ++i) {
      stepper.step(d);
      contacts += d->ncon;
    }
    step_cpu.push_back(util::threadCpuSeconds() - t);
    r.wall += step_cpu.back();
    r.steps += kChunk;
    t = util::threadCpuSeconds();
    for (int i = 0; i < kChunk; ++i) mj_step(m, d);
    mj_step_cpu.push_back(util::threadCpuSeconds() - t);
  }
  const auto per_step = [](std::vector<double> chunks) {
    std::nth_element(chunks.begin(), chunks.begin() + static_cast<long>(chunks.size() / 2),
                     chunks.end());
    return chunks[chunks.size() / 2] / kChunk;
  };
  r.step_s = per_step(step_cpu);
  r.mj_step_s = per_step(mj_step_cpu);
  r.world_step_s = per_step(world_cpu);
  r.contacts = static_cast<double>(contacts) / static_cast<double>(r.steps);
  r.still_held = sim::holdsNeedle(world, problem->start.arm, closure.min_normal_force);
  return r;
}

struct TimedBatch {
  experiment::BatchResult batch;
  double cpu = 0;  // process CPU seconds during the batch
};

TimedBatch timeBatch(const experiment::ExperimentConfig& config, int jobs,
                     const execution::ExecutorRegistry& registry) {
  const TempDir dir;
  experiment::BatchOptions options;
  options.jobs = jobs;
  options.out_dir = dir.path().string();
  options.quiet = true;
  TimedBatch t;
  const double cpu0 = util::processCpuSeconds();
  t.batch = experiment::runBatch(
      config, [&registry] { return std::make_unique<experiment::PhysicsTrialRunner>(registry); },
      options);
  t.cpu = util::processCpuSeconds() - cpu0;
  return t;
}

double meanWall(const experiment::BatchResult& b) {
  double sum = 0;
  for (const auto& r : b.records) sum += r.wall_time;
  return b.records.empty() ? 0.0 : sum / static_cast<double>(b.records.size());
}

double rateOf(const experiment::BatchResult& b) {
  return b.wall_time > 0 ? b.ran / b.wall_time : 0.0;
}

int differing(const experiment::BatchResult& a, const experiment::BatchResult& b) {
  int n = 0;
  for (std::size_t i = 0; i < std::min(a.records.size(), b.records.size()); ++i) {
    if (a.records[i].outcome != b.records[i].outcome ||
        a.records[i].sim_time != b.records[i].sim_time) {
      ++n;
    }
  }
  return n + static_cast<int>(std::max(a.records.size(), b.records.size()) -
                              std::min(a.records.size(), b.records.size()));
}

void row(const char* name, const std::string& value) {
  std::printf("| %-34s | %s |\n", name, value.c_str());
}

std::string fmt(const char* format, double a, double b = 0, double c = 0, double d = 0) {
  char buf[200];
  std::snprintf(buf, sizeof(buf), format, a, b, c, d);
  return buf;
}

// Planning alone on the real scene: `problems` random problems as in the paper's Section VI,
// each with its own seeded streams, with the default condition's planner settings.
BenchFigures benchPlanning(int problems) {
  const experiment::ResolvedCondition condition;
  const experiment::ConditionScene setup(condition);
  const motion::SceneValidity& validity = *setup.validity;
  const planning::PlannerConfig config = condition.planner;
  std::vector<double> times, cpu_times, checks;
  std::vector<long> iterations;
  std::map<int, int> handoffs, states;
  int solved = 0, within_limit = 0, generated = 0;
  // Every plan's states, bit for bit: a lever that should not change the plans keeps it.
  std::uint64_t digest = util::kFnvOffset;
  const auto hashBytes = [&digest](const void* p, std::size_t n) {
    digest = util::fnv1a64(std::string_view(static_cast<const char*>(p), n), digest);
  };
  for (int i = 0; i < problems; ++i) {
    const std::uint64_t seed = util::trialSeed(1, 0, i);
    util::Rng problem_rng = util::makeStream(seed, "problem");
    util::Rng planner_rng = util::makeStream(seed, "planner");
    const auto problem = planning::generateProblem(validity, config, problem_rng);
    if (!problem) continue;
    ++generated;
    const long checks0 = validity.checker().checks();
    const double cpu0 = util::threadCpuSeconds();
    const auto plan =
        planning::planRegrasp(problem->start, problem->goal, validity, config, planner_rng);
    cpu_times.push_back(util::threadCpuSeconds() - cpu0);
    checks.push_back(static_cast<double>(validity.checker().checks() - checks0));
    times.push_back(plan.planning_time);
    iterations.push_back(plan.iterations);
    hashBytes(&plan.iterations, sizeof(plan.iterations));
    for (const auto& s : plan.path.states) {
      hashBytes(&s.arm, sizeof(s.arm));
      hashBytes(&s.grasp, sizeof(s.grasp));
      hashBytes(s.needle.matrix().data(), 16 * sizeof(double));
    }
    if (plan.solved) {
      ++solved;
      if (plan.planning_time <= 1.0) ++within_limit;
      handoffs[plan.path.handoffs()]++;
      states[static_cast<int>(plan.path.states.size())]++;
    }
  }
  std::sort(cpu_times.begin(), cpu_times.end());
  std::sort(checks.begin(), checks.end());
  const auto quantileOf = [](const std::vector<double>& v, double q) {
    return v.empty() ? 0.0 : v[static_cast<std::size_t>(q * static_cast<double>(v.size() - 1))];
  };
  std::sort(times.begin(), times.end());
  auto quantile = [&](double q) {
    return times.empty()
               ? 0.0
               : times[static_cast<std::size_t>(q * static_cast<double>(times.size() - 1))];
  };
  std::printf("planning on the real scene: %d problems (%d generated), time limit %.1f s\n",
              problems, generated, config.time_limit);
  std::printf("  solved %d (%.1f%%), within 1 s %d (%.1f%%)\n", solved,
              100.0 * solved / std::max(1, generated), within_limit,
              100.0 * within_limit / std::max(1, generated));
  std::printf("  planning time: median %.1f ms, p95 %.1f ms, max %.1f ms (wall)\n",
              1e3 * quantile(0.5), 1e3 * quantile(0.95), 1e3 * quantile(1.0));
  std::printf("  planning CPU: median %.1f ms, p95 %.1f ms, max %.1f ms (this thread)\n",
              1e3 * quantileOf(cpu_times, 0.5), 1e3 * quantileOf(cpu_times, 0.95),
              1e3 * quantileOf(cpu_times, 1.0));
  std::printf("  collision checks per plan: median %.0f, p95 %.0f\n", quantileOf(checks, 0.5),
              quantileOf(checks, 0.95));
  std::sort(iterations.begin(), iterations.end());
  if (!iterations.empty()) {
    std::printf("  iterations: median %ld, p95 %ld, max %ld\n", iterations[iterations.size() / 2],
                iterations[iterations.size() * 95 / 100], iterations.back());
  }
  std::printf("  handoffs:");
  for (const auto& [h, n] : handoffs) std::printf(" %d:%d", h, n);
  std::printf("\n  states:");
  for (const auto& [k, n] : states) std::printf(" %d:%d", k, n);
  std::printf("\n  plans digest: %s (the same plans give the same digest)\n",
              util::hex64(digest).c_str());
  const auto spread = [&](const std::vector<double>& v, double scale) {
    return BenchFigures{{"median", scale * quantileOf(v, 0.5)},
                        {"p95", scale * quantileOf(v, 0.95)},
                        {"max", scale * quantileOf(v, 1.0)}};
  };
  return BenchFigures{{"bench", "planning"},
                      {"problems", problems},
                      {"generated", generated},
                      {"solved", solved},
                      {"within_1s", within_limit},
                      {"time_limit_s", config.time_limit},
                      {"wall_ms", spread(times, 1e3)},
                      {"cpu_ms", spread(cpu_times, 1e3)},
                      {"checks_per_plan", spread(checks, 1.0)},
                      {"plans_digest", util::hex64(digest)}};
}

BenchFigures benchTrials(const BenchOptions& o, const execution::ExecutorRegistry& registry);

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
    ToolBenchOptions tools = o.tools;
    tools.file = o.file;
    tools.condition = o.tracker.condition;
    figures = benchTools(tools, registry);
  } else if (o.tracker.poses > 0) {
    TrackerBenchOptions tracker = o.tracker;
    tracker.file = o.file;
    tracker.settings = o.settings;
    figures = benchTracker(tracker, registry);
  } else if (o.planning_problems > 0) {
    figures = benchPlanning(o.planning_problems);
  } else {
    figures = benchTrials(o, registry);
  }
  if (o.json_path.empty()) return;
  double load[1] = {0.0};
  figures["machine"] = {{"hardware_threads", std::thread::hardware_concurrency()},
                        {"load_average_at_end", getloadavg(load, 1) == 1 ? load[0] : -1.0},
                        {"mujoco", mj_versionString()},
                        {"git_revision", util::buildInfo().revision},
                        {"source_state", util::buildInfo().source_state}};
  experiment::writeFileAtomic(
      o.json_path, figures.dump(2, ' ', false, nlohmann::json::error_handler_t::replace) + "\n");
}

// The default bench: step rate, trial throughput at 1 and 2 jobs, and where the time goes.
BenchFigures benchTrials(const BenchOptions& o, const execution::ExecutorRegistry& registry) {
  if (!(o.seconds > 0) || !std::isfinite(o.seconds)) {
    throw util::InputError("--seconds must be > 0");
  }
  auto experiments = experiment::loadExperimentList(o.file, registry);
  if (experiments.size() != 1) {
    throw util::InputError(o.file + ": bench needs a single experiment, not a list file");
  }
  experiment::ExperimentConfig config = experiments.front();
  experiment::applyTrialsOverride(config, o.trials);
  for (const auto& s : o.settings) experiment::applySetting(config, s, registry);
  const int total = config.trials * static_cast<int>(config.conditions.size());
  // Other processes skew every figure here, the parallel efficiency most: say how busy we were.
  double load[1] = {0.0};
  const bool have_load = getloadavg(load, 1) == 1;
  std::fprintf(stderr, "needlebench bench: steps for %.1f s, then %d trials of %s twice...\n",
               o.seconds, total, config.name.c_str());

  const StepRate step = measureStepRate(config.conditions.front(), o.seconds);
  const TimedBatch one = timeBatch(config, 1, registry);
  const TimedBatch two = timeBatch(config, 2, registry);

  // Where the single-threaded wall time went. No observer runs in these trials, so wall time is
  // planning + physics + everything else (IK, collision checks, setup, bookkeeping).
  const double dt = config.conditions.front().simulation.timestep;
  double wall = 0, planning = 0, replanning = 0, steps = 0;
  for (const auto& r : one.batch.records) {
    wall += r.wall_time;
    planning += r.planning_time;
    replanning += r.replanning_time;
    steps += std::round(r.sim_time / dt);
  }
  const double physics = steps * step.step_s;
  const double world_physics = steps * step.world_step_s;
  const double other = wall - planning - replanning - physics;
  const double pct = wall > 0 ? 100.0 / wall : 0.0;
  const double r1 = rateOf(one.batch), r2 = rateOf(two.batch);
  auto batchRow = [](const TimedBatch& t) {
    const experiment::BatchResult& b = t.batch;
    return fmt("%.0f trials in %.1f s: %.2f trials/s, %.2f s/trial", b.ran, b.wall_time, rateOf(b),
               meanWall(b)) +
           fmt("; CPU %.1f s = %.2f cores busy", t.cpu, b.wall_time > 0 ? t.cpu / b.wall_time : 0);
  };

  std::printf("needlebench bench (%u hardware threads, MuJoCo %s, load average %s at start)\n\n",
              std::thread::hardware_concurrency(), mj_versionString(),
              have_load ? fmt("%.2f", load[0]).c_str() : "unknown");
  std::printf("| %-34s | %s |\n|%s|%s|\n", "measure", "value", std::string(36, '-').c_str(),
              std::string(60, '-').c_str());
  row(fmt("physics step, held needle (dt %.2f ms)", 1e3 * dt).c_str(),
      fmt("%.1f us/step CPU (%.0f steps/s, %.1f contacts), %.1fx real time", 1e6 * step.step_s,
          1.0 / step.step_s, step.contacts, dt / step.step_s) +
          (step.still_held ? "" : "; grip lost during the run"));
  row("  mj_step on the same states",
      fmt("%.1f us/step CPU (the stepper: x%.2f)", 1e6 * step.mj_step_s,
          step.mj_step_s > 0 ? step.step_s / step.mj_step_s : 0.0));
  row("World::step (controls + checks)",
      fmt("%.1f us/step CPU (%.0f steps/s)", 1e6 * step.world_step_s, 1.0 / step.world_step_s));
  row("scene setup (compile + validity)", fmt("%.0f ms", 1e3 * step.setup_s));
  row(("trials, jobs=1 (" + config.name + ")").c_str(), batchRow(one));
  row("trials, jobs=2", batchRow(two));
  row("parallel efficiency (r2/r1)/2", fmt("%.2f", r1 > 0 ? r2 / r1 / 2.0 : 0.0));
  const int diff = differing(one.batch, two.batch);
  row("jobs=1 vs jobs=2 outcomes", diff == 0 ? std::string("identical (outcome and sim time)")
                                             : std::to_string(diff) + " trials differ");
  row("simulated time, jobs=1", fmt("%.1f s (%.0f steps), %.1f s/trial", steps * dt, steps,
                                    steps * dt / std::max(1, one.batch.ran)));
  row("wall time, jobs=1 (sum of trials)", fmt("%.1f s", wall));
  row("  planning", fmt("%.1f s (%.0f%%)", planning, planning * pct));
  row("  replanning / corrections", fmt("%.1f s (%.0f%%)", replanning, replanning * pct));
  row("  physics (steps x cost)", fmt("%.1f s (%.0f%%)", physics, physics * pct));
  row("  outside physics and planning", fmt("%.1f s (%.0f%%)", other, other * pct));
  row("  of which World::step overhead",
      fmt("%.1f s (%.0f%%)", world_physics - physics, (world_physics - physics) * pct));
  row("trial cost / (steps x bare step)",
      fmt("%.2f (CPU %.1f s over %.0f steps at %.1f us)", physics > 0 ? one.cpu / physics : 0.0,
          one.cpu, steps, 1e6 * step.step_s));
  std::printf(
      "\nThe per-step cost is measured with the needle held in one gripper; handoffs, with both "
      "\njaws on it, cost more, so the physics share is an estimate. The physics step is\n"
      "sim::ImplicitStepper, as in trials (mj_step's bits, without 2.2.2's dense derivative).\n"
      "Planning includes redrawn "
      "problems.\nWith fewer free cores than jobs (see 'cores busy' and the load average), the "
      "efficiency\nmeasures the machine's load, not needlebench.\n");
  const auto batchFigures = [](const TimedBatch& t) {
    return BenchFigures{{"trials", t.batch.ran},
                        {"wall_s", t.batch.wall_time},
                        {"cpu_s", t.cpu},
                        {"s_per_trial", meanWall(t.batch)}};
  };
  return BenchFigures{{"bench", "trials"},
                      {"experiment", config.name},
                      {"load_average_at_start", have_load ? load[0] : -1.0},
                      {"step_us", 1e6 * step.step_s},
                      {"mj_step_us", 1e6 * step.mj_step_s},
                      {"world_step_us", 1e6 * step.world_step_s},
                      {"contacts", step.contacts},
                      {"grip_held", step.still_held},
                      {"setup_ms", 1e3 * step.setup_s},
                      {"jobs1", batchFigures(one)},
                      {"jobs2", batchFigures(two)},
                      {"parallel_efficiency", r1 > 0 ? r2 / r1 / 2.0 : 0.0},
                      {"outcomes_differ", diff},
                      {"steps", steps},
                      {"wall_split_s",
                       {{"total", wall},
                        {"planning", planning},
                        {"replanning", replanning},
                        {"physics", physics},
                        {"other", other}}},
                      {"cost_ratio", physics > 0 ? one.cpu / physics : 0.0}};
}

}  // namespace

void addBenchCommand(CLI::App& app, const execution::ExecutorRegistry& registry) {
  auto* cmd = app.add_subcommand(
      "bench", "Measure step rate, trial throughput (1 and 2 threads) and time split");
  auto o = std::make_shared<BenchOptions>();
  cmd->add_option("--seconds", o->seconds, "Wall seconds of the physics step measurement")
      ->capture_default_str();
  cmd->add_option("--experiment,--file,-f", o->file, "Experiment YAML for the trial timings")
      ->capture_default_str();
  cmd->add_option("--trials", o->trials, "Trials per condition (jobs=1 and jobs=2 each run them)")
      ->capture_default_str();
  cmd->add_option("--set", o->settings, "SECTION.KEY=VALUE, as for run");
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
