// The referee's rules, tried the way a method under test would try to get round them: a
// handoff it calls the last, a handoff done with raw joint control, and re-arming the hold watch
// to forget a slip. Each is refused: the release is perturbed, the slip is kept.
#include <gtest/gtest.h>

#include "../execution/scene_bench.hpp"
#include "execution/executor.hpp"
#include "motion/handoff.hpp"
#include "referee/referee.hpp"
#include "sim/grip.hpp"

namespace needlebench::referee {
namespace {

using execution::ExecutionContext;
using execution::ExecutionResult;
using execution::ExecutionStatus;
using execution::ExecutorParams;
using execution::Judge;
using execution::SceneBench;
using execution::TruthTracker;

uncertainty::PerturbationSpec paperSpec() {
  return uncertainty::PerturbationSpec{
      true, 0.2, 0.01, 0.5, 0.25, 0.25, uncertainty::PerturbationHold::kContact};
}

// A handoff situation placed, with a referee that knows a plan of `plan_handoffs` handoffs.
struct Refereed {
  explicit Refereed(int plan_handoffs, std::uint64_t seed = 4) {
    std::tie(s, t) = b.handoffSituation(seed);
    b.place(s);
    judge = std::make_unique<Judge>(b, s.arm, paperSpec(), grasp::SlipTolerance{}, plan_handoffs);
    ctx = std::make_unique<ExecutionContext>(judge->wiring(tracker), ExecutorParams{});
    plan = motion::planHandoff(b.setup, t.arm, b.world.armJoints(t.arm), b.world.armJoints(s.arm),
                               s.needle, b.validity.graspTransform(t.grasp), &b.validity.checker());
  }
  SceneBench b;
  TruthTracker tracker{b.world};
  planning::HybridState s, t;
  std::unique_ptr<Judge> judge;
  std::unique_ptr<ExecutionContext> ctx;
  motion::HandoffPlan plan;
};

// Route: `last_handoff = true` on a handoff that is not the plan's last. The referee counts the
// plan's handoffs: the first of two is perturbed whatever the executor says.
TEST(Referee, AHandoffTheExecutorCallsTheLastIsPerturbedUnlessThePlanSaysSo) {
  Refereed r(2);
  ASSERT_TRUE(r.plan.ok()) << r.plan.detail;
  ExecutionResult result;
  ASSERT_EQ(r.ctx->runHandoff(r.plan, r.t.arm, /*last_handoff=*/true, /*last_segment=*/false,
                              execution::RetreatPolicy::kAsPlanned, result),
            ExecutionStatus::kCompleted)
      << result.detail;
  EXPECT_EQ(r.judge->referee.injections(), 1);
  ASSERT_EQ(r.judge->referee.releases().size(), 1u);
  EXPECT_TRUE(r.judge->referee.releases()[0].injected);
  EXPECT_EQ(r.ctx->holdingArm(), r.t.arm);
}

// The plan's final handoff is never perturbed, whatever the executor says of it.
TEST(Referee, ThePlansFinalHandoffIsNotPerturbed) {
  Refereed r(1);
  ASSERT_TRUE(r.plan.ok()) << r.plan.detail;
  ExecutionResult result;
  ASSERT_EQ(r.ctx->runHandoff(r.plan, r.t.arm, /*last_handoff=*/false, /*last_segment=*/true,
                              execution::RetreatPolicy::kAsPlanned, result),
            ExecutionStatus::kCompleted)
      << result.detail;
  EXPECT_EQ(r.judge->referee.injections(), 0);
  EXPECT_EQ(r.judge->referee.releasesCompleted(), 1);
}

// Route: a handoff made with raw joint control (no primitive). The referee sees the giving jaws
// let go while the receiving ones hold and perturbs the release like a primitive's; the watch
// moves to the receiving arm.
TEST(Referee, AHandoffByRawJointControlIsDetectedAndPerturbed) {
  Refereed r(2);
  ASSERT_TRUE(r.plan.ok()) << r.plan.detail;
  ExecutionResult result;
  const int giving = r.s.arm, receiving = r.t.arm;
  // The receiving arm along the planned approach, jaws open, then closed on the wire.
  r.b.world.setJawTarget(receiving, r.b.closure.open_command);
  ASSERT_EQ(r.ctx->follow(r.plan.to_pregrasp, result), ExecutionStatus::kCompleted);
  ASSERT_EQ(r.ctx->follow(r.plan.approach, result), ExecutionStatus::kCompleted);
  const robot::JointVector q_recv = r.ctx->joints(receiving);
  ASSERT_EQ(r.ctx->stepJoints(receiving, q_recv, r.b.closure.close_command, 300, result),
            ExecutionStatus::kCompleted)
      << result.detail;
  ASSERT_TRUE(r.ctx->contacts().holds[static_cast<std::size_t>(receiving)]);
  EXPECT_EQ(r.judge->referee.injections(), 0);
  // The giving jaws opened by raw control.
  const robot::JointVector q_give = r.ctx->joints(giving);
  r.ctx->stepJoints(giving, q_give, r.b.closure.open_command, 150, result);
  EXPECT_EQ(r.judge->referee.releasesCompleted(), 1);
  EXPECT_EQ(r.judge->referee.injections(), 1);
  EXPECT_EQ(r.ctx->holdingArm(), receiving);
  ASSERT_EQ(r.judge->referee.releases().size(), 1u);
  EXPECT_TRUE(r.judge->referee.releases()[0].injected);
  bool logged = false;
  for (const Event& e : r.judge->log.events()) {
    logged = logged || e.text.find("not a handoff primitive") != std::string::npos;
  }
  EXPECT_TRUE(logged);
}

// Route: re-arming the watch (holdWith, checkHeld) to forget a slip. Two slips of 0.6 mm, each
// below the 1 mm tolerance, with a re-arm between them: the referee measures 1.2 mm against the
// hold's own reference and calls I.
TEST(Referee, ReArmingDoesNotResetTheSlipReference) {
  Refereed r(1);
  const int arm = r.s.arm;
  auto slide = [&](double metres) {
    geometry::Pose needle = r.b.world.needlePose();
    needle.translation() += metres * r.b.world.toolTipPose(arm).linear().col(2);
    r.b.world.setNeedlePose(needle);
    r.b.world.forward();
  };
  ExecutionResult result;
  slide(0.0006);
  EXPECT_EQ(r.ctx->checkHeld(arm, result), ExecutionStatus::kCompleted) << result.detail;
  r.ctx->holdWith(arm);
  r.ctx->checkHeld(1 - arm, result);  // a claim about the other arm resets nothing either
  slide(0.0006);
  EXPECT_EQ(r.ctx->checkHeld(arm, result), ExecutionStatus::kInsecureGrasp) << result.detail;
  ASSERT_TRUE(r.judge->referee.physicsEvent().has_value());
  EXPECT_EQ(r.judge->referee.physicsEvent()->verdict, Verdict::kInsecureGrasp);
}

// A needle that leaves the jaws is not a slip in them: moved 5 cm out of them, it is D once no arm
// held it for drop_time (the slip is measured only while the jaws hold it), and "ejected" when it
// left faster than falling and the jaws' own motion explain (issue 29: 163 of 177 needles flung
// across the room counted as I).
TEST(Referee, ANeedleOutOfTheJawsIsDroppedNotSlippedAndEjectedWhenFast) {
  for (const double speed : {0.0, 2.0}) {
    Refereed r(1);
    const int arm = r.s.arm;
    geometry::Pose needle = r.b.world.needlePose();
    needle.translation().z() += 0.05;
    r.b.world.setNeedlePose(needle);
    r.b.world.data()->qvel[r.b.world.index().needle_dof] = speed;  // m/s along x
    r.b.world.forward();
    ExecutionResult result;
    ExecutionStatus status = ExecutionStatus::kCompleted;
    for (int i = 0; i < 40 && status == ExecutionStatus::kCompleted; ++i) {
      r.b.world.step();
      status = r.ctx->checkHeld(arm, result);
    }
    ASSERT_TRUE(r.judge->referee.physicsEvent().has_value());
    const PhysicsEvent e = *r.judge->referee.physicsEvent();
    std::printf("moved out at %.1f m/s: %s\n", speed, e.detail.c_str());
    EXPECT_EQ(e.verdict, Verdict::kDropped);
    EXPECT_EQ(e.detail.find("ejected") != std::string::npos, speed > HoldWatch::kEjectionSpeed);
  }
}

// The referee's lines that carry the truth (the injected values, the measured needle motion) are
// marked, so that only a privileged reader sees them; the executor's own lines are not.
TEST(Referee, TruthLinesAreMarked) {
  Refereed r(2);
  ASSERT_TRUE(r.plan.ok()) << r.plan.detail;
  ExecutionResult result;
  r.ctx->log("executor: my own line");
  r.ctx->runHandoff(r.plan, r.t.arm, false, false, execution::RetreatPolicy::kAsPlanned, result);
  int truth = 0;
  for (const Event& e : r.judge->log.events()) {
    if (e.text.rfind("perturbation about", 0) == 0 ||
        e.text.rfind("release: needle moved", 0) == 0) {
      EXPECT_TRUE(e.truth) << e.text;
      ++truth;
    }
    if (e.text == "executor: my own line") {
      EXPECT_FALSE(e.truth);
    }
  }
  EXPECT_EQ(truth, 2);
}

// Route: ask the trial's planner for a plan from a made-up state so that the next release counts
// as the final one. A plan from the state the needle is in moves the final handoff; one from
// another holder, or from a needle pose beyond the tolerance, is logged and changes nothing.
TEST(Referee, OnlyAReplanFromTheTrueStateMovesTheFinalHandoff) {
  Refereed r(2);
  Referee& ref = r.judge->referee;
  const geometry::Pose truth = r.b.world.needlePose();
  geometry::Pose near = truth;
  near.translation().x() += 0.5 * Referee::kReplanStartPosition;
  geometry::Pose far = truth;
  far.translation().x() += 2.0 * Referee::kReplanStartPosition;
  const geometry::Pose turned =
      truth * geometry::makePose(geometry::Vec3::Zero(),
                                 geometry::rotationAboutAxis(geometry::Vec3::UnitZ(),
                                                             2.0 * Referee::kReplanStartRotation));
  EXPECT_EQ(ref.finalHandoff(), 2);
  ref.planReplaced(1, r.s.arm, far);
  ref.planReplaced(1, r.s.arm, turned);
  ref.planReplaced(1, 1 - r.s.arm, truth);
  EXPECT_EQ(ref.finalHandoff(), 2);
  int ignored = 0;
  for (const Event& e : r.judge->log.events()) {
    ignored += e.text.find("is not the state the needle is in") != std::string::npos;
  }
  EXPECT_EQ(ignored, 3);
  ref.planReplaced(1, r.s.arm, near);
  EXPECT_EQ(ref.finalHandoff(), 1);
  // Counted from the releases so far: after this plan's one handoff, none is left unperturbed.
  ASSERT_TRUE(r.plan.ok()) << r.plan.detail;
  ExecutionResult result;
  ASSERT_EQ(r.ctx->runHandoff(r.plan, r.t.arm, false, false, execution::RetreatPolicy::kAsPlanned,
                              result),
            ExecutionStatus::kCompleted)
      << result.detail;
  EXPECT_EQ(ref.injections(), 0);
  ref.planReplaced(0, r.t.arm, r.b.world.needlePose());
  EXPECT_EQ(ref.finalHandoff(), 1);  // a plan with no handoff leaves every later release perturbed
}

}  // namespace
}  // namespace needlebench::referee
