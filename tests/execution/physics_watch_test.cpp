// The context's physics watch, measured: one drop window (grasp.drop_time) whether the needle
// is let go of during a command or found unheld after one (checkHeld), and a drop that ends the
// trial for every later command.
#include <gtest/gtest.h>

#include "execution/executor.hpp"
#include "scene_bench.hpp"
#include "sim/grip.hpp"

namespace needlebench::execution {
namespace {

struct Watched {
  SceneBench b;
  TruthTracker tracker{b.world};
  // drop_time 0.02 s; slip tolerances out of reach: opened jaws let the wire slide (I with the
  // defaults) before it leaves them, and these tests watch the drop.
  grasp::SlipTolerance tolerance{1.0, 10.0, 0.02};
  std::unique_ptr<Judge> judge;
  std::unique_ptr<ExecutionContext> ctx;
  int arm = 0;

  Watched() {
    const auto st = b.handoffSituation(3);
    arm = st.first.arm;
    b.place(st.first);
    judge = std::make_unique<Judge>(b, arm, uncertainty::PerturbationSpec{}, tolerance);
    ctx = std::make_unique<ExecutionContext>(judge->wiring(tracker), ExecutorParams{});
  }
  std::optional<referee::PhysicsEvent> event() const { return judge->referee.physicsEvent(); }
  bool held() const { return sim::holdsNeedle(b.world, arm, b.closure.min_normal_force); }
};

// The holding jaws open one step at a time until they let go of the wire: checkHeld at that
// instant is not yet D (the old instant rule said D); the needle is D once it has been held by
// no jaw for drop_time, neither sooner nor much later.
TEST(PhysicsWatch, CheckHeldUsesTheWatchsDropWindow) {
  Watched w;
  ExecutionResult result;
  const robot::JointVector q = w.ctx->joints(w.arm);
  ASSERT_TRUE(w.held());
  int opening = 0;
  while (w.held() && opening < 500) {
    ASSERT_EQ(w.ctx->stepJoints(w.arm, q, 0.6, 1, result), ExecutionStatus::kCompleted);
    ++opening;
  }
  ASSERT_FALSE(w.held()) << "the opened jaws still hold the wire after 0.5 s";
  const double let_go = w.ctx->time();
  EXPECT_EQ(w.ctx->checkHeld(w.arm, result), ExecutionStatus::kCompleted) << result.detail;
  EXPECT_FALSE(w.event().has_value());
  // The watch runs on through the next command and calls it D after drop_time.
  EXPECT_EQ(w.ctx->stepJoints(w.arm, q, 0.6, 200, result), ExecutionStatus::kDropped);
  ASSERT_TRUE(w.event().has_value());
  EXPECT_EQ(w.event()->verdict, referee::Verdict::kDropped);
  const double window = w.event()->time - let_go;
  EXPECT_GE(window, w.tolerance.drop_time - 1.5 * w.b.world.timestep());
  EXPECT_LE(window, w.tolerance.drop_time + 1.5 * w.b.world.timestep());
}

// After a drop every command returns the recorded status and moves nothing; checkHeld and
// watchStatus say the same.
TEST(PhysicsWatch, ADropEndsTheTrialForEveryLaterCommand) {
  Watched w;
  ExecutionResult result;
  const robot::JointVector q = w.ctx->joints(w.arm);
  ASSERT_EQ(w.ctx->stepJoints(w.arm, q, 0.6, 1000, result), ExecutionStatus::kDropped);
  ASSERT_TRUE(w.ctx->stopped());
  const double t = w.ctx->time();
  const std::string detail = w.event()->detail;
  ExecutionResult later;
  EXPECT_EQ(w.ctx->stepJoints(w.arm, q, 0.0, 100, later), ExecutionStatus::kDropped);
  EXPECT_EQ(later.detail, detail);
  EXPECT_EQ(w.ctx->follow(motion::JointTrajectory{}, later), ExecutionStatus::kDropped);
  EXPECT_EQ(w.ctx->handoffTo(0, false, false, later), ExecutionStatus::kDropped);
  EXPECT_EQ(w.ctx->checkHeld(w.arm, later), ExecutionStatus::kDropped);
  EXPECT_EQ(w.ctx->watchStatus(later), ExecutionStatus::kDropped);
  EXPECT_EQ(w.ctx->time(), t);
  // The end-of-trial window does nothing more either.
  w.judge->referee.awaitHold();
  EXPECT_EQ(w.ctx->time(), t);
}

}  // namespace
}  // namespace needlebench::execution
