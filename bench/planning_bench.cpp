// Hybrid regrasp planner on random problems (paper Section VI style) in the synthetic world:
// success rate and planning-time distribution, plus the world calls per plan so the cost in the
// MuJoCo/IK world can be estimated as calls x cost per call.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

#include <benchmark/benchmark.h>

#include "planning/planner.hpp"
#include "planning/synthetic_world.hpp"
#include "util/seed.hpp"

namespace {

using needlebench::planning::NearestNeighborsKind;
using needlebench::planning::PlannerConfig;
using needlebench::planning::PlanResult;
using needlebench::planning::RegraspProblem;
using needlebench::planning::SyntheticWorld;
using needlebench::planning::SyntheticWorldConfig;

constexpr std::uint64_t kMasterSeed = 20240601;

std::vector<RegraspProblem> makeProblems(const SyntheticWorld& world, const PlannerConfig& config,
                                         int count) {
  std::vector<RegraspProblem> problems;
  for (int i = 0; i < count; ++i) {
    auto rng =
        needlebench::util::makeStream(needlebench::util::trialSeed(kMasterSeed, 0, i), "problem");
    if (auto p = needlebench::planning::generateProblem(world, config, rng)) {
      problems.push_back(*p);
    }
  }
  return problems;
}

double percentile(std::vector<double> v, double q) {
  std::sort(v.begin(), v.end());
  const auto rank = static_cast<size_t>(std::ceil(q * static_cast<double>(v.size())));
  return v[std::max<size_t>(rank, 1) - 1];
}

// One pass over `count` problems; counters carry the figures.
void runProblems(benchmark::State& state, const PlannerConfig& config,
                 const SyntheticWorldConfig& world_config, int count) {
  const SyntheticWorld generator(world_config);
  const std::vector<RegraspProblem> problems = makeProblems(generator, config, count);
  std::vector<double> times;
  int solved = 0;
  long handoffs = 0;
  long states = 0;
  long iterations = 0;
  SyntheticWorld world(world_config);
  for (auto _ : state) {
    times.clear();
    solved = 0;
    handoffs = states = iterations = 0;
    world = SyntheticWorld(world_config);  // fresh call counters
    for (size_t i = 0; i < problems.size(); ++i) {
      auto rng = needlebench::util::makeStream(
          needlebench::util::trialSeed(kMasterSeed, 0, static_cast<int>(i)), "planner");
      const PlanResult r = needlebench::planning::planRegrasp(problems[i].start, problems[i].goal,
                                                              world, config, rng);
      times.push_back(r.planning_time);
      iterations += r.iterations;
      if (r.solved) {
        ++solved;
        handoffs += r.path.handoffs();
        states += static_cast<long>(r.path.states.size());
      }
    }
  }
  const auto n = static_cast<double>(problems.size());
  state.counters["problems"] = n;
  state.counters["success_rate"] = solved / n;
  state.counters["median_ms"] = 1e3 * percentile(times, 0.5);
  state.counters["p95_ms"] = 1e3 * percentile(times, 0.95);
  state.counters["max_ms"] = 1e3 * percentile(times, 1.0);
  state.counters["iterations"] = static_cast<double>(iterations) / n;
  state.counters["handoffs"] = solved > 0 ? static_cast<double>(handoffs) / solved : 0.0;
  state.counters["path_states"] = solved > 0 ? static_cast<double>(states) / solved : 0.0;
  state.counters["state_calls"] = static_cast<double>(world.stateChecks()) / n;
  state.counters["transfer_calls"] = static_cast<double>(world.transferChecks()) / n;
  state.counters["handoff_calls"] = static_cast<double>(world.handoffChecks()) / n;
}

// Every problem solvable: the parity rule off, wall and handoff zone on.
SyntheticWorldConfig connectedWorld() {
  SyntheticWorldConfig w;
  w.parity_rule = false;
  return w;
}

void BM_RandomProblemsLinear(benchmark::State& state) {
  runProblems(state, PlannerConfig{}, connectedWorld(), 1000);
}
BENCHMARK(BM_RandomProblemsLinear)->Iterations(1)->Unit(benchmark::kSecond);

void BM_RandomProblemsGnat(benchmark::State& state) {
  PlannerConfig config;
  config.nearest_neighbors = NearestNeighborsKind::kGnat;
  runProblems(state, config, connectedWorld(), 1000);
}
BENCHMARK(BM_RandomProblemsGnat)->Iterations(1)->Unit(benchmark::kSecond);

void BM_RandomProblemsNoKeyBalance(benchmark::State& state) {
  PlannerConfig config;
  config.key_balance = 0.0;  // the plain Voronoi-biased extension
  runProblems(state, config, connectedWorld(), 1000);
}
BENCHMARK(BM_RandomProblemsNoKeyBalance)->Iterations(1)->Unit(benchmark::kSecond);

// With the parity rule about half the goals are unreachable: they cost the whole time limit.
void BM_RandomProblemsParity(benchmark::State& state) {
  PlannerConfig config;
  config.time_limit = 0.05;
  runProblems(state, config, SyntheticWorldConfig{}, 200);
}
BENCHMARK(BM_RandomProblemsParity)->Iterations(1)->Unit(benchmark::kSecond);

// One plan per iteration, cycling through the problems, for the usual timing statistics.
void BM_PlanOne(benchmark::State& state) {
  const PlannerConfig config;
  const SyntheticWorld world(connectedWorld());
  const std::vector<RegraspProblem> problems = makeProblems(world, config, 100);
  size_t i = 0;
  for (auto _ : state) {
    auto rng = needlebench::util::makeStream(static_cast<std::uint64_t>(i), "planner");
    PlanResult r =
        needlebench::planning::planRegrasp(problems[i].start, problems[i].goal, world, config, rng);
    benchmark::DoNotOptimize(r);
    i = (i + 1) % problems.size();
  }
}
BENCHMARK(BM_PlanOne)->Unit(benchmark::kMillisecond);

}  // namespace
