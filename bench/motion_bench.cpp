// The costs the planner and the executors pay per query on the real scene: one collision check
// of a held-needle configuration, one handoff validity (IK, approach, release, park, all
// checked), and one physics step with the needle held by contacts.
#include <benchmark/benchmark.h>

#include "experiment/trial.hpp"
#include "motion/handoff.hpp"
#include "planning/planner.hpp"
#include "util/seed.hpp"

namespace {

using namespace needlebench;

struct Held {
  experiment::ResolvedCondition condition;
  experiment::ConditionScene scene{condition};
  planning::HybridState state;
  Held() {
    util::Rng rng = util::makeStream(util::trialSeed(1, 0, 0), "problem");
    state = planning::generateProblem(*scene.validity, planning::PlannerConfig{}, rng)->start;
  }
};

void BM_CollisionCheckHeldNeedle(benchmark::State& st) {
  Held h;
  motion::SceneConfiguration c;
  c.q[static_cast<std::size_t>(h.state.arm)] = h.scene.validity->holdingJoints(h.state).q;
  c.q[static_cast<std::size_t>(1 - h.state.arm)] =
      h.scene.arms.park[static_cast<std::size_t>(1 - h.state.arm)];
  c.needle = h.state.needle;
  c.touch[static_cast<std::size_t>(h.state.arm)] = motion::NeedleTouch::kHand;
  for (auto _ : st) benchmark::DoNotOptimize(h.scene.validity->checker().collisionFree(c));
}
BENCHMARK(BM_CollisionCheckHeldNeedle)->Unit(benchmark::kMicrosecond);

void BM_HandoffValidity(benchmark::State& st) {
  Held h;
  const int other = 1 - h.state.arm;
  int grasp = 0;
  for (auto _ : st) {
    benchmark::DoNotOptimize(h.scene.validity->handoffValid(h.state, other, grasp));
    grasp = (grasp + 1) % h.scene.grasps.size();
  }
}
BENCHMARK(BM_HandoffValidity)->Unit(benchmark::kMillisecond);

void BM_PhysicsStepHeldNeedle(benchmark::State& st) {
  Held h;
  sim::World world(h.scene.scene);
  const grasp::ClosureSettings closure;
  motion::placeHeldNeedle(world, h.scene.arms, h.scene.grasps, closure, h.state.arm,
                          h.scene.grasps[h.state.grasp], h.state.needle);
  for (auto _ : st) world.step();
}
BENCHMARK(BM_PhysicsStepHeldNeedle)->Unit(benchmark::kMicrosecond);

}  // namespace
