#include "benchmarks/trial_bench.hpp"

#include <stdlib.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <memory>
#include <stdexcept>
#include <string>
#include <system_error>
#include <thread>
#include <vector>

#include <mujoco/mujoco.h>

#include "description/config.hpp"
#include "grasp/grasp_set.hpp"
#include "motion/handoff.hpp"
#include "motion/primitives.hpp"
#include "motion/scene_validity.hpp"
#include "planning/planner.hpp"
#include "runner/batch.hpp"
#include "runner/trial.hpp"
#include "sim/grip.hpp"
#include "sim/world.hpp"
#include "util/error.hpp"
#include "util/seed.hpp"
#include "util/timing.hpp"

namespace needlebench::benchmarks {
namespace {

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
  double step_s = 0;       // bare physics step (mj_step, as trials step)
  double reference_s = 0;  // passive mj_step of the reference scene (0: none measured)
  int reference_contacts = 0;
  double world_step_s = 0;  // World::step (controls, gravity compensation, health check)
  double contacts = 0;      // mean contacts during the bare steps
  long steps = 0;
  double wall = 0;
  bool still_held = false;
  double setup_s = 0;  // scene compile, arm setup, D_grasp and validity, as a trial's first use
};

// The condition's scene with the needle held by one arm (the start state of a drawn problem), the
// other arm parked: the load of a transfer segment without its motion. Costs in thread CPU time.
// A scene stepped passively from its initial state, as `mujoco-testspeed FILE` steps it (no
// controls), restarted every kReferenceRun steps so that it stays in the regime testspeed times.
class PassiveReference {
 public:
  explicit PassiveReference(const std::string& path) {
    char error[1000] = "";
    m_ = mj_loadXML(path.c_str(), nullptr, error, sizeof error);
    if (!m_) throw util::InputError(path + ": " + error);
    d_ = mj_makeData(m_);
  }
  ~PassiveReference() {
    mj_deleteData(d_);
    mj_deleteModel(m_);
  }
  PassiveReference(const PassiveReference&) = delete;
  PassiveReference& operator=(const PassiveReference&) = delete;
  void step(int n) {
    for (int i = 0; i < n; ++i) {
      if (steps_++ % kReferenceRun == 0) mj_resetData(m_, d_);
      mj_step(m_, d_);
      contacts_ += d_->ncon;
    }
  }
  double meanContacts() const { return steps_ > 0 ? double(contacts_) / double(steps_) : 0.0; }

 private:
  static constexpr long kReferenceRun = 2000;
  mjModel* m_ = nullptr;
  mjData* d_ = nullptr;
  long steps_ = 0;
  long contacts_ = 0;
};

StepRate measureStepRate(const description::ResolvedCondition& c, double seconds,
                         const std::string& reference_scene) {
  const auto t0 = util::WallClock::now();
  const runner::ConditionScene setup(c);
  const auto& scene = setup.scene;
  const motion::ArmSetup& arms = setup.arms;
  const grasp::GraspSet& grasps = setup.grasps;
  const motion::SceneValidity& validity = *setup.validity;
  const double setup_s = util::secondsSince(t0);
  util::Rng rng = util::makeStream(1, "problem");
  const auto problem = planning::generateProblem(validity, c.planner, rng);
  if (!problem) throw std::runtime_error("bench: no valid start state drawn");
  sim::World world(scene);
  std::string why;
  const grasp::ClosureSettings closure = runner::closureSettingsFor(c.grasp);
  if (!motion::placeHeldNeedle(world, arms, grasps, closure, problem->start.arm,
                               grasps[problem->start.grasp], problem->start.needle, &why)) {
    throw std::runtime_error("bench: start state not placeable: " + why);
  }
  world.step(static_cast<int>(0.2 / world.timestep()));  // settle the grip: steady contacts

  StepRate r;
  r.setup_s = setup_s;
  // World::step, the bare mj_step and the reference scene's passive step in alternating chunks,
  // so that load from other processes falls on all alike; each cost is the median over the
  // chunks, so that a burst of load during a few chunks does not move it. World::step leaves
  // ctrl and the gravity compensation in place for the bare chunks that follow.
  constexpr int kChunk = 200;
  mjModel* m = world.model();
  mjData* d = world.data();
  std::unique_ptr<PassiveReference> reference;
  if (!reference_scene.empty()) reference = std::make_unique<PassiveReference>(reference_scene);
  long contacts = 0;
  std::vector<double> world_cpu, step_cpu, reference_cpu;
  const auto start = util::WallClock::now();
  while (util::secondsSince(start) < seconds) {
    double t = util::threadCpuSeconds();
    world.step(kChunk);
    world_cpu.push_back(util::threadCpuSeconds() - t);
    t = util::threadCpuSeconds();
    for (int i = 0; i < kChunk; ++i) {
      mj_step(m, d);
      contacts += d->ncon;
    }
    step_cpu.push_back(util::threadCpuSeconds() - t);
    r.wall += step_cpu.back();
    r.steps += kChunk;
    if (reference) {
      t = util::threadCpuSeconds();
      reference->step(kChunk);
      reference_cpu.push_back(util::threadCpuSeconds() - t);
    }
  }
  const auto per_step = [](std::vector<double> chunks) {
    if (chunks.empty()) return 0.0;
    std::nth_element(chunks.begin(), chunks.begin() + static_cast<long>(chunks.size() / 2),
                     chunks.end());
    return chunks[chunks.size() / 2] / kChunk;
  };
  r.step_s = per_step(step_cpu);
  r.reference_s = per_step(reference_cpu);
  if (reference) r.reference_contacts = static_cast<int>(std::lround(reference->meanContacts()));
  r.world_step_s = per_step(world_cpu);
  r.contacts = static_cast<double>(contacts) / static_cast<double>(r.steps);
  r.still_held = sim::holdsNeedle(world, problem->start.arm, closure.min_normal_force);
  return r;
}

struct TimedBatch {
  runner::BatchResult batch;
  double cpu = 0;  // process CPU seconds during the batch
};

TimedBatch timeBatch(const description::ExperimentConfig& config, int jobs,
                     const execution::ExecutorRegistry& registry) {
  const TempDir dir;
  runner::BatchOptions options;
  options.jobs = jobs;
  options.out_dir = dir.path().string();
  options.quiet = true;
  TimedBatch t;
  const double cpu0 = util::processCpuSeconds();
  t.batch = runner::runBatch(
      config, [&registry] { return std::make_unique<runner::PhysicsTrialRunner>(registry); },
      options);
  t.cpu = util::processCpuSeconds() - cpu0;
  return t;
}

double meanWall(const runner::BatchResult& b) {
  double sum = 0;
  for (const auto& r : b.records) sum += r.wall_time;
  return b.records.empty() ? 0.0 : sum / static_cast<double>(b.records.size());
}

double rateOf(const runner::BatchResult& b) { return b.wall_time > 0 ? b.ran / b.wall_time : 0.0; }

int differing(const runner::BatchResult& a, const runner::BatchResult& b) {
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

void row(std::FILE* out, const char* name, const std::string& value) {
  std::fprintf(out, "| %-34s | %s |\n", name, value.c_str());
}

std::string fmt(const char* format, double a, double b = 0, double c = 0, double d = 0) {
  char buf[200];
  std::snprintf(buf, sizeof(buf), format, a, b, c, d);
  return buf;
}

}  // namespace

BenchFigures benchTrials(const TrialBenchOptions& o, const execution::ExecutorRegistry& registry,
                         std::FILE* out) {
  if (!(o.seconds > 0) || !std::isfinite(o.seconds)) {
    throw util::InputError("--seconds must be > 0");
  }
  auto experiments = description::loadExperimentList(o.file, registry);
  if (experiments.size() != 1) {
    throw util::InputError(o.file + ": bench needs a single experiment, not a list file");
  }
  description::ExperimentConfig config = experiments.front();
  description::applyTrialsOverride(config, o.trials);
  for (const auto& s : o.settings) description::applySetting(config, s, registry);
  const int total = config.trials * static_cast<int>(config.conditions.size());
  // Other processes skew every figure here, the parallel efficiency most: say how busy we were.
  double load[1] = {0.0};
  const bool have_load = getloadavg(load, 1) == 1;
  std::fprintf(stderr, "needlebench bench: steps for %.1f s, then %d trials of %s twice...\n",
               o.seconds, total, config.name.c_str());

  const StepRate step = measureStepRate(config.conditions.front(), o.seconds, o.reference_scene);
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
    const runner::BatchResult& b = t.batch;
    return fmt("%.0f trials in %.1f s: %.2f trials/s, %.2f s/trial", b.ran, b.wall_time, rateOf(b),
               meanWall(b)) +
           fmt("; CPU %.1f s = %.2f cores busy", t.cpu, b.wall_time > 0 ? t.cpu / b.wall_time : 0);
  };

  std::fprintf(out,
               "needlebench bench (%u hardware threads, MuJoCo %s, load average %s at start)\n\n",
               std::thread::hardware_concurrency(), mj_versionString(),
               have_load ? fmt("%.2f", load[0]).c_str() : "unknown");
  std::fprintf(out, "| %-34s | %s |\n|%s|%s|\n", "measure", "value", std::string(36, '-').c_str(),
               std::string(60, '-').c_str());
  row(out, fmt("physics step, held needle (dt %.2f ms)", 1e3 * dt).c_str(),
      fmt("%.1f us/step CPU (%.0f steps/s, %.1f contacts), %.1fx real time", 1e6 * step.step_s,
          1.0 / step.step_s, step.contacts, dt / step.step_s) +
          (step.still_held ? "" : "; grip lost during the run"));
  if (step.reference_s > 0) {
    row(out, "  passive step, reference scene",
        fmt("%.1f us/step CPU (%.0f contacts", 1e6 * step.reference_s, step.reference_contacts) +
            "; " + std::filesystem::path(o.reference_scene).filename().string() +
            fmt("): the held-needle step is x%.2f of it", step.step_s / step.reference_s));
  }
  row(out, "World::step (controls + checks)",
      fmt("%.1f us/step CPU (%.0f steps/s)", 1e6 * step.world_step_s, 1.0 / step.world_step_s));
  row(out, "scene setup (compile + validity)", fmt("%.0f ms", 1e3 * step.setup_s));
  row(out, ("trials, jobs=1 (" + config.name + ")").c_str(), batchRow(one));
  row(out, "trials, jobs=2", batchRow(two));
  row(out, "parallel efficiency (r2/r1)/2", fmt("%.2f", r1 > 0 ? r2 / r1 / 2.0 : 0.0));
  const int diff = differing(one.batch, two.batch);
  row(out, "jobs=1 vs jobs=2 outcomes",
      diff == 0 ? std::string("identical (outcome and sim time)")
                : std::to_string(diff) + " trials differ");
  row(out, "simulated time, jobs=1",
      fmt("%.1f s (%.0f steps), %.1f s/trial", steps * dt, steps,
          steps * dt / std::max(1, one.batch.ran)));
  row(out, "wall time, jobs=1 (sum of trials)", fmt("%.1f s", wall));
  row(out, "  planning", fmt("%.1f s (%.0f%%)", planning, planning * pct));
  row(out, "  replanning / corrections", fmt("%.1f s (%.0f%%)", replanning, replanning * pct));
  row(out, "  physics (steps x cost)", fmt("%.1f s (%.0f%%)", physics, physics * pct));
  row(out, "  outside physics and planning", fmt("%.1f s (%.0f%%)", other, other * pct));
  row(out, "  of which World::step overhead",
      fmt("%.1f s (%.0f%%)", world_physics - physics, (world_physics - physics) * pct));
  row(out, "trial cost / (steps x bare step)",
      fmt("%.2f (CPU %.1f s over %.0f steps at %.1f us)", physics > 0 ? one.cpu / physics : 0.0,
          one.cpu, steps, 1e6 * step.step_s));
  std::fprintf(
      out,
      "\nThe per-step cost is measured with the needle held in one gripper; handoffs, with both "
      "\njaws on it, cost more, so the physics share is an estimate. The reference scene is "
      "stepped\n"
      "passively from its initial state in the same run, as mujoco-testspeed steps it.\n"
      "Planning includes redrawn "
      "problems.\nWith fewer free cores than jobs (see 'cores busy' and the load average), the "
      "efficiency\nmeasures the machine's load, not needlebench.\n");
  const auto batchFigures = [](const TimedBatch& t) {
    return BenchFigures{{"trials", t.batch.ran},
                        {"wall_s", t.batch.wall_time},
                        {"cpu_s", t.cpu},
                        {"s_per_trial", meanWall(t.batch)}};
  };
  return BenchFigures{
      {"bench", "trials"},
      {"experiment", config.name},
      {"load_average_at_start", have_load ? load[0] : -1.0},
      {"step_us", 1e6 * step.step_s},
      {"reference_step_us", 1e6 * step.reference_s},
      {"step_over_reference", step.reference_s > 0 ? step.step_s / step.reference_s : 0.0},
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

}  // namespace needlebench::benchmarks
