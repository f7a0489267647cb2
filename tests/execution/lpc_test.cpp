// The branches of Algorithms 1 and 2 on constructed situations, in the physics.
#include <gtest/gtest.h>

#include "execution/lpc.hpp"
#include "execution/observation.hpp"
#include "motion/handoff.hpp"
#include "motion/scene_validity.hpp"
#include "planning/planner.hpp"
#include "scene_bench.hpp"

namespace needlebench::execution {
namespace {

using geometry::Pose;
using geometry::Vec3;

// Reports the true needle pose shifted by a fixed offset: a constructed tracking error.
class OffsetTracker : public TruthTracker {
 public:
  using TruthTracker::TruthTracker;
  Pose observe(const vision::SensorView&) override {
    Pose p = world_.needlePose();
    p.translation() += offset;
    return p;
  }
  Vec3 offset = Vec3::Zero();
};

// Never finds the needle.
class BlindTracker : public TruthTracker {
 public:
  using TruthTracker::TruthTracker;
  vision::NeedleObservation track(const vision::SensorView& view,
                                  const vision::TrackingHint& hint) override {
    ++calls;
    prior = hint.prior;
    vision::NeedleObservation o;
    o.needle = observe(view);
    o.lost = true;
    o.why = "needle not seen";
    return o;
  }
  int calls = 0;
  std::optional<Pose> prior;
};

struct Bench : SceneBench {
  OffsetTracker tracker{world};
  std::unique_ptr<Judge> judge;
  std::unique_ptr<ExecutionContext> ctx;

  // The needle held at s, and the referee and the context from there on.
  void place(const planning::HybridState& s) {
    SceneBench::place(s);
    ctx.reset();
    judge = std::make_unique<Judge>(*this, s.arm);
    ctx = std::make_unique<ExecutionContext>(judge->wiring(tracker), ExecutorParams{});
  }
  grasp::HoldVerdict verdict() const { return judge->referee.watch().verdict(); }

  Segment handoffSegment(const planning::HybridState& s, const planning::HybridState& t) {
    planning::HybridPath path;
    path.states = {s, t};
    path.primitives = {planning::Primitive::kHandoff};
    std::vector<Segment> segments;
    std::string why;
    EXPECT_TRUE(buildSegments(path, *ctx, world.armJoints(s.arm), segments, why)) << why;
    return segments.front();
  }
};

TEST(CorrectTransfer, BlockedStepTowardNonGoalSucceedsTowardGoalFails) {
  for (const bool is_goal : {false, true}) {
    Bench b;
    const auto [s, unused] = b.handoffSituation(3);
    b.place(s);
    // A target 8 cm below: the steps toward it end in the table or out of reach.
    planning::HybridState target = s;
    target.needle.translation().z() -= 0.08;
    ExecutionResult result;
    beginSegment(*b.ctx, s.arm);
    const bool ok = correctTransfer(*b.ctx, target, is_goal, result);
    EXPECT_EQ(b.verdict(), grasp::HoldVerdict::kHolding);
    EXPECT_EQ(ok, !is_goal);
    EXPECT_GT(result.corrections, 0) << "it should make progress before the step is invalid";
    EXPECT_LT(b.world.needlePose().translation().z(), s.needle.translation().z() - 0.005);
  }
}

TEST(CorrectTransfer, ReachesAReachableTargetWithinEpsilon) {
  Bench b;
  const auto [s, unused] = b.handoffSituation(4);
  b.place(s);
  planning::HybridState target = s;
  target.needle.translation() += Vec3(0.004, -0.003, 0.002);
  ExecutionResult result;
  ASSERT_TRUE(b.validity.transferValid(s, target.needle));
  beginSegment(*b.ctx, s.arm);
  EXPECT_TRUE(correctTransfer(*b.ctx, target, true, result));
  EXPECT_EQ(b.verdict(), grasp::HoldVerdict::kHolding);
  const auto err = geometry::poseError(b.world.needlePose(), target.needle);
  EXPECT_LT(err.position, b.ctx->params().epsilon_position);
  EXPECT_LT(err.rotation, b.ctx->params().epsilon_rotation);
}

TEST(CorrectHandoff, SmallPerturbationKeepsTheOriginalPath) {
  Bench b;
  const auto [s, t] = b.handoffSituation(5);
  b.place(s);
  const Segment original = b.handoffSegment(s, t);
  b.tracker.offset = Vec3(0.0002, 0.0, 0.0);  // below epsilon_position (1 mm)
  motion::HandoffPlan new_path;
  ExecutionResult result;
  EXPECT_EQ(correctHandoff(*b.ctx, s, t, original, new_path, result),
            HandoffCorrection::kOriginalPath);
  EXPECT_EQ(new_path.approach.q.back(), original.handoff.approach.q.back());
}

TEST(CorrectHandoff, LargerPerturbationReplansTheHandoffAtTheObservedPose) {
  Bench b;
  const auto [s, t] = b.handoffSituation(6);
  b.place(s);
  const Segment original = b.handoffSegment(s, t);
  b.tracker.offset = Vec3(0.002, 0.0, 0.0);
  motion::HandoffPlan new_path;
  ExecutionResult result;
  const HandoffCorrection c = correctHandoff(*b.ctx, s, t, original, new_path, result);
  ASSERT_EQ(c, HandoffCorrection::kReplanned) << result.detail;
  // The new grasp pose is the target grasp at the observed (shifted) needle pose.
  const Pose tip = b.setup.base[t.arm] * b.setup.kinematics.forward(new_path.approach.q.back());
  // The physics held needle (what the tracker reports, shifted).
  const Pose held = b.world.needlePose();
  const Pose expected_tip =
      geometry::makePose(held.translation() + b.tracker.offset, Eigen::Matrix3d(held.linear())) *
      b.validity.graspTransform(t.grasp);
  EXPECT_LT(geometry::poseError(tip, expected_tip).position, 1e-6);
}

TEST(CorrectHandoff, UnreplannableHandoffFallsBackToOriginalGraspPathWithNewRelease) {
  Bench b;
  const auto [s, t] = b.handoffSituation(7);
  b.place(s);
  const Segment original = b.handoffSegment(s, t);
  // The tracker places the needle 15 cm away: no handoff can be planned there, while the
  // original grasp path stays collision-free and the giving arm can still back off.
  b.tracker.offset = Vec3(0.0, 0.15, 0.0);
  motion::HandoffPlan new_path;
  ExecutionResult result;
  const HandoffCorrection c = correctHandoff(*b.ctx, s, t, original, new_path, result);
  ASSERT_EQ(c, HandoffCorrection::kFallback) << result.detail;
  EXPECT_EQ(new_path.approach.q.back(), original.handoff.approach.q.back());
  EXPECT_FALSE(new_path.retreat.empty());
  EXPECT_FALSE(new_path.to_park.empty());
}

// SameRS compares each joint in its own unit: the insertion joint in metres, the rest in radians.
TEST(CorrectHandoff, SameRobotStateUsesEachJointsOwnUnit) {
  ExecutorParams p;  // 0.02 rad, 0.001 m
  robot::JointVector a = robot::JointVector::Zero();
  robot::JointVector b = a;
  b(2) = 0.0015;  // 1.5 mm of insertion: beyond 1 mm, although far below 0.02 "rad"
  EXPECT_FALSE(sameRobotState(a, b, p));
  b(2) = 0.0005;
  EXPECT_TRUE(sameRobotState(a, b, p));
  b(4) = 0.019;
  EXPECT_TRUE(sameRobotState(a, b, p));
  b(4) = 0.021;
  EXPECT_FALSE(sameRobotState(a, b, p));
}

}  // namespace
}  // namespace needlebench::execution

namespace needlebench::execution {
namespace {

TEST(Observe, ALostTrackIsRetriedThenEndsTheExecutionWithTheReason) {
  Bench b;
  BlindTracker blind{b.world};
  const auto [s, unused] = b.handoffSituation(3);
  b.place(s);
  // The bench's world and setup, another tracker, two retries 10 steps apart.
  ExecutionWiring blind_wiring = b.judge->wiring(blind);
  blind_wiring.tracking_retry = RetryPolicy{2, 10};
  ExecutionContext blind_ctx(blind_wiring, ExecutorParams{});
  const double t0 = b.world.time();
  try {
    blind_ctx.observe(0, 0);
    FAIL() << "no TrackingLost";
  } catch (const TrackingLost& e) {
    EXPECT_NE(
        std::string(e.what()).find("needle tracking lost after 3 observations: needle not seen"),
        std::string::npos)
        << e.what();
  }
  EXPECT_EQ(blind.calls, 3);
  EXPECT_NEAR(b.world.time() - t0, 20 * b.world.timestep(), 1e-9);
  ASSERT_FALSE(b.judge->log.events().empty());
  EXPECT_NE(b.judge->log.events().back().text.find("needle tracking lost"), std::string::npos);
  // The prior: where the planned grasp puts the needle from the arm's readings.
  ASSERT_TRUE(blind.prior.has_value());
  const Pose believed = b.setup.base[0] * b.setup.kinematics.forward(b.world.armJoints(0));
  EXPECT_LT((blind.prior->translation() -
             (believed * b.validity.graspTransform(0).inverse()).translation())
                .norm(),
            1e-12);
}

}  // namespace
}  // namespace needlebench::execution
