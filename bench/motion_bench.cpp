// The costs the planner and the executors pay per query on the real scene: one collision check
// of a held-needle configuration (full, through mj_collision for comparison, and as a moving
// arm's sample), a joint move's checks, one handoff validity (IK, approach, release, park, all
// checked), and one physics step with the needle held by contacts (sim::ImplicitStepper, mj_step
// for comparison, and the stepper's velocity derivative alone), and the hold watch's check that
// follows every step a trial takes while an arm holds the needle.
#include <benchmark/benchmark.h>

#include "execution/executor.hpp"
#include "motion/handoff.hpp"
#include "planning/planner.hpp"
#include "referee/referee.hpp"
#include "runner/trial.hpp"
#include "util/seed.hpp"

namespace {

using namespace needlebench;

struct Held {
  description::ResolvedCondition condition;
  runner::ConditionScene scene{condition};
  planning::HybridState state;
  Held() {
    util::Rng rng = util::makeStream(util::trialSeed(1, 0, 0), "problem");
    state = planning::generateProblem(*scene.validity, planning::PlannerConfig{}, rng)->start;
  }
  // The problem's start: one arm holds the needle, the other is parked.
  motion::SceneConfiguration configuration() const {
    const auto holding = static_cast<std::size_t>(state.arm);
    const auto free = static_cast<std::size_t>(1 - state.arm);
    motion::SceneConfiguration c;
    c.q[holding] = scene.validity->holdingJoints(state).q;
    c.q[free] = scene.arms.park[free];
    c.needle = state.needle;
    c.touch[holding] = motion::NeedleTouch::kHand;
    return c;
  }
};

void BM_CollisionCheckHeldNeedle(benchmark::State& st) {
  Held h;
  const motion::SceneConfiguration c = h.configuration();
  for (auto _ : st) benchmark::DoNotOptimize(h.scene.validity->checker().collisionFree(c));
}
BENCHMARK(BM_CollisionCheckHeldNeedle)->Unit(benchmark::kMicrosecond);

// The same check through mj_collision (its broadphase at every call) instead of the candidate
// pairs: what the pair list saves.
void BM_CollisionCheckHeldNeedleMujocoSweep(benchmark::State& st) {
  Held h;
  motion::SceneChecker checker(h.scene.scene, motion::SceneChecker::kDefaultClearance,
                               motion::ContactSweep::kMujoco);
  const motion::SceneConfiguration c = h.configuration();
  for (auto _ : st) benchmark::DoNotOptimize(checker.collisionFree(c));
}
BENCHMARK(BM_CollisionCheckHeldNeedleMujocoSweep)->Unit(benchmark::kMicrosecond);

// The same scene as a sample of the free arm's motion (motion::MotionCheck after its first full
// check): only the moving arm's pairs are tested, the holding hand on the needle is not.
void BM_CollisionCheckMovingArmSample(benchmark::State& st) {
  Held h;
  const int free_arm = 1 - h.state.arm;
  const motion::SceneConfiguration c = h.configuration();
  motion::MotionCheck check(h.scene.validity->checker(), free_arm, false);
  if (!check.collisionFree(c)) st.SkipWithError("the held-needle scene collides");
  for (auto _ : st) benchmark::DoNotOptimize(check.collisionFree(c));
}
BENCHMARK(BM_CollisionCheckMovingArmSample)->Unit(benchmark::kMicrosecond);

// The free arm from park to a pre-grasp beside the held needle, every sample checked: the
// planner's most frequent motion (each candidate handoff's to-pre-grasp move).
void BM_JointMoveFromPark(benchmark::State& st) {
  Held h;
  const int free_arm = 1 - h.state.arm;
  const auto giving = h.scene.validity->holdingJoints(h.state).q;
  motion::CheckContext ctx;
  ctx.checker = &h.scene.validity->checker();
  ctx.scene.q[static_cast<std::size_t>(h.state.arm)] = giving;
  ctx.scene.jaw[static_cast<std::size_t>(free_arm)] = h.scene.arms.jaw_open;
  ctx.scene.needle = h.state.needle;
  ctx.scene.touch[static_cast<std::size_t>(h.state.arm)] = motion::NeedleTouch::kHand;
  // Halfway from park toward the needle: clear of it, a long sweep of every joint.
  const auto& park = h.scene.arms.park[static_cast<std::size_t>(free_arm)];
  robot::JointVector to = park;
  to(0) += 0.5;
  to(1) -= 0.3;
  to(2) += 0.03;
  to(3) += 1.0;
  for (auto _ : st) {
    const auto plan = motion::planJointMove(h.scene.arms, free_arm, park, to, ctx);
    benchmark::DoNotOptimize(plan.ok());
  }
}
BENCHMARK(BM_JointMoveFromPark)->Unit(benchmark::kMicrosecond);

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

// A world with the problem's needle held by contacts in its arm's jaws.
std::unique_ptr<sim::World> heldWorld(const Held& h) {
  auto world = std::make_unique<sim::World>(h.scene.scene);
  const grasp::ClosureSettings closure;
  motion::placeHeldNeedle(*world, h.scene.arms, h.scene.grasps, closure, h.state.arm,
                          h.scene.grasps[h.state.grasp], h.state.needle);
  return world;
}

void BM_PhysicsStepHeldNeedle(benchmark::State& st) {
  Held h;
  const auto world = heldWorld(h);
  for (auto _ : st) world->step();
}
BENCHMARK(BM_PhysicsStepHeldNeedle)->Unit(benchmark::kMicrosecond);

// The referee's per-step work at the held-needle state: the hold watch's check (slip of the held
// grasp, both blades' normal forces), run after every step of a command, and the release
// detector (both arms' holds), run after every physics step of the trial.
void BM_HoldWatchCheck(benchmark::State& st) {
  Held h;
  const auto world = heldWorld(h);
  for (int i = 0; i < 50; ++i) world->step();  // settle the contacts so the grasp is held
  const grasp::ClosureSettings closure;
  referee::HoldWatch watch(closure, grasp::SlipTolerance{}, h.scene.grasps);
  watch.startHold(*world, h.state.arm);
  if (!watch.check(*world)) st.SkipWithError("the settled grasp is not held");
  for (auto _ : st) benchmark::DoNotOptimize(watch.check(*world));
}
BENCHMARK(BM_HoldWatchCheck)->Unit(benchmark::kMicrosecond);

void BM_RefereeAfterStep(benchmark::State& st) {
  Held h;
  const auto world = heldWorld(h);
  for (int i = 0; i < 50; ++i) world->step();
  const grasp::ClosureSettings closure;
  util::Rng rng(1);
  referee::PerturbationInjector injector(uncertainty::PerturbationSpec{},
                                         referee::PerturbationMode::kInjected, rng);
  referee::EventLog log;
  referee::Referee judge(*world, h.scene.grasps, closure, grasp::SlipTolerance{}, injector, log, 1,
                         h.state.arm);
  for (auto _ : st) judge.afterStep(*world);
}
BENCHMARK(BM_RefereeAfterStep)->Unit(benchmark::kMicrosecond);

}  // namespace
