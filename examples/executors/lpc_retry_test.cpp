// The example executor on a constructed miss: a tracker that misreports the needle for its first
// observation makes LPC's replanned handoff close 6 mm short of the wire. Without retries that
// is a missed grasp (M); with one retry, the needle observed again is handed over and held.
#include <gtest/gtest.h>

#include "execution/segments.hpp"
#include "lpc_retry.hpp"
#include "scene_bench.hpp"  // tests/execution: a scene and a valid handoff situation
#include "sim/grip.hpp"

namespace needlebench::examples {
namespace {

using geometry::Pose;
using geometry::Vec3;

// Reports the needle shifted by `offset` for the first `wrong` observations, then the truth.
class FlakyTracker : public execution::TruthTracker {
 public:
  using TruthTracker::TruthTracker;
  Pose observe(const vision::SensorView&) override {
    Pose p = world_.needlePose();
    if (observations_++ < wrong) p.translation() += offset;
    return p;
  }
  Vec3 offset = Vec3::Zero();
  int wrong = 0;

 private:
  int observations_ = 0;
};

struct Attempt {
  execution::ExecutionResult result;
  std::optional<referee::PhysicsEvent> event;  // what the runner would class the trial by
  std::vector<referee::ReleaseRecord> releases;
  bool receiving_holds = false;
};

Attempt runWithRetries(int retries) {
  execution::SceneBench b;
  const auto [s, t] = b.handoffSituation(4);
  b.place(s);
  planning::HybridPath plan;
  plan.states = {s, t};
  plan.primitives = {planning::Primitive::kHandoff};
  FlakyTracker tracker(b.world);
  execution::Judge judge(b, s.arm);
  execution::ExecutionContext ctx(judge.wiring(tracker), execution::ExecutorParams{});
  // Short of the grasp along the receiving jaws' approach (pre-grasp -> grasp), by 6 mm: the
  // jaws (wire 4 mm from their tip) close in front of it.
  std::vector<execution::Segment> segments;
  std::string why;
  EXPECT_TRUE(execution::buildSegments(plan, ctx, b.world.armJoints(s.arm), segments, why)) << why;
  const auto& approach = segments.front().handoff.approach;
  const Vec3 from =
      (b.setup.base[t.arm] * b.setup.kinematics.forward(approach.q.front())).translation();
  const Vec3 to =
      (b.setup.base[t.arm] * b.setup.kinematics.forward(approach.q.back())).translation();
  tracker.offset = -0.006 * (to - from).normalized();
  tracker.wrong = 1;

  LpcRetryExecutor executor(retries);
  Attempt run;
  run.result = executor.run(plan, ctx);
  run.event = judge.referee.physicsEvent();
  run.releases = judge.referee.releases();
  run.receiving_holds = sim::holdsNeedle(b.world, t.arm, b.closure.min_normal_force);
  for (const auto& e : judge.log.events()) std::printf("[%7.3f] %s\n", e.time, e.text.c_str());
  return run;
}

TEST(LpcRetry, WithoutRetriesAMissedClosureIsAMissedGrasp) {
  const Attempt run = runWithRetries(0);
  EXPECT_EQ(run.result.status, execution::ExecutionStatus::kMissedGrasp) << run.result.detail;
  EXPECT_EQ(run.result.handoffs, 1);
  EXPECT_FALSE(run.receiving_holds);
  // The runner's record says M: the closure missed and none held after it.
  ASSERT_TRUE(run.event.has_value());
  EXPECT_EQ(run.event->verdict, referee::Verdict::kMissedGrasp);
  // The missed closure is logged with its own re-orientation, and no release.
  ASSERT_EQ(run.releases.size(), 1u);
  EXPECT_FALSE(run.releases[0].released);
  EXPECT_EQ(run.releases[0].stopped, "M");
}

TEST(LpcRetry, ARetryAfterObservingAgainHandsTheNeedleOver) {
  const Attempt run = runWithRetries(1);
  EXPECT_EQ(run.result.status, execution::ExecutionStatus::kCompleted) << run.result.detail;
  EXPECT_EQ(run.result.handoffs, 2);  // the missed closure and the held one
  // The held closure makes the missed one good: no physics event is left to decide the trial.
  EXPECT_FALSE(run.event.has_value());
  ASSERT_EQ(run.releases.size(), 2u);
  EXPECT_FALSE(run.releases[0].released);
  EXPECT_TRUE(run.releases[1].released);
  EXPECT_EQ(run.releases[1].stopped, "");
  EXPECT_TRUE(run.receiving_holds);
}

// Registered by name with its own parameter, and built through the registry.
TEST(LpcRetry, RegisteredWithItsParameters) {
  execution::ExecutorRegistry registry = execution::ExecutorRegistry::withBuiltins();
  addLpcRetry(registry);
  const execution::ExecutorDescription* d = registry.find("lpc_retry");
  ASSERT_NE(d, nullptr);
  ASSERT_NE(d->parameter("retries"), nullptr);
  ASSERT_NE(d->parameter("epsilon_position"), nullptr);
  EXPECT_EQ(d->defaults().integer("retries"), 1);
  EXPECT_NE(registry.make("lpc_retry", d->defaults(), {}), nullptr);
  EXPECT_THROW(addLpcRetry(registry), std::invalid_argument);  // a name is registered once
}

}  // namespace
}  // namespace needlebench::examples
