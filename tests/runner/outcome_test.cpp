// The runner's outcome rules as plain functions: the final-state classification and the codes.
#include "runner/outcome.hpp"

#include <gtest/gtest.h>

namespace needlebench::runner {
namespace {

FinalState heldByGoalArm() {
  FinalState s;
  s.goal_arm_holds = true;
  s.needle_position_error = 0.001;
  s.needle_rotation_error = 0.05;
  s.grasp_position_error = 0.0015;
  s.grasp_rotation_error = 0.09;
  return s;
}

TEST(OutcomeRules, GoalArmAloneWithinToleranceSucceeds) {
  std::string why = "stale";
  EXPECT_EQ(classifyFinished(heldByGoalArm(), 0.002, 0.1, &why), Outcome::kSuccess);
  EXPECT_EQ(why, "");
}

TEST(OutcomeRules, AnyErrorBeyondItsToleranceIsT) {
  for (int which = 0; which < 4; ++which) {
    FinalState s = heldByGoalArm();
    double* field[] = {&s.needle_position_error, &s.needle_rotation_error, &s.grasp_position_error,
                       &s.grasp_rotation_error};
    *field[which] = which % 2 == 0 ? 0.0021 : 0.11;
    std::string why;
    EXPECT_EQ(classifyFinished(s, 0.002, 0.1, &why), Outcome::kOutOfTolerance) << which;
    EXPECT_NE(why.find("from the goal"), std::string::npos);
  }
}

TEST(OutcomeRules, NoHolderIsDAndTheWrongOrBothArmsAreT) {
  FinalState s = heldByGoalArm();
  s.goal_arm_holds = false;
  EXPECT_EQ(classifyFinished(s, 0.002, 0.1), Outcome::kDropped);
  s.other_arm_holds = true;  // the needle ended in the other arm
  EXPECT_EQ(classifyFinished(s, 0.002, 0.1), Outcome::kOutOfTolerance);
  s.goal_arm_holds = true;  // both still hold it: the release never happened
  std::string why;
  EXPECT_EQ(classifyFinished(s, 0.002, 0.1, &why), Outcome::kOutOfTolerance);
  EXPECT_EQ(why, "goal arm does not hold the needle alone");
}

TEST(OutcomeRules, CodesRoundTrip) {
  for (Outcome o : {Outcome::kSuccess, Outcome::kCorrectionFailed, Outcome::kInsecureGrasp,
                    Outcome::kMissedGrasp, Outcome::kDropped, Outcome::kOutOfTolerance,
                    Outcome::kSimulationError}) {
    EXPECT_EQ(outcomeFromCode(outcomeCode(o)), o);
  }
  EXPECT_FALSE(outcomeFromCode('X').has_value());
}

// The physics alone decides I, M and D: a recorded event wins over whatever the executor
// returned; without one, giving up is F and so is claiming an I, M or D; completing leaves the
// final state to decide.
TEST(OutcomeRules, ThePhysicsEventDecidesWhateverTheExecutorReturned) {
  for (ExecutorEnd end :
       {ExecutorEnd::kCompleted, ExecutorEnd::kGaveUp, ExecutorEnd::kClaimedEvent}) {
    for (Outcome event : {Outcome::kInsecureGrasp, Outcome::kMissedGrasp, Outcome::kDropped}) {
      bool claimed = true;
      EXPECT_EQ(classifyRun(end, event, &claimed), event);
      EXPECT_FALSE(claimed);
    }
  }
}

TEST(OutcomeRules, WithoutAPhysicsEventTheExecutorCompletesOrGivesUp) {
  bool claimed = true;
  EXPECT_EQ(classifyRun(ExecutorEnd::kCompleted, std::nullopt, &claimed), std::nullopt);
  EXPECT_FALSE(claimed);
  EXPECT_EQ(classifyRun(ExecutorEnd::kGaveUp, std::nullopt, &claimed), Outcome::kCorrectionFailed);
  EXPECT_FALSE(claimed);
  // An I, M or D the physics never recorded is the executor giving up.
  EXPECT_EQ(classifyRun(ExecutorEnd::kClaimedEvent, std::nullopt, &claimed),
            Outcome::kCorrectionFailed);
  EXPECT_TRUE(claimed);
}

}  // namespace
}  // namespace needlebench::runner
