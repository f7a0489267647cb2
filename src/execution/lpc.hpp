// Local path correction: Algorithms 1 and 2 of the paper, as functions the LPC executor
// (Algorithm 3) calls and tests can call on constructed situations.
#pragma once

#include "execution/segments.hpp"

namespace needlebench::execution {

// Algorithm 1, CorrectTransfer: while the observed needle is farther than epsilon from the
// target, plan a Cartesian step of bounded length toward it, execute it and observe again. An
// invalid step returns Succeeded (true) unless the target is the goal (then Failure, false).
bool correctTransfer(ExecutionContext& ctx, const planning::HybridState& target,
                     bool target_is_goal, ExecutionResult& result);

// Algorithm 2's RobotJointDist(hq_cur_ideal, hq_pert) < epsilon, per joint in its own unit:
// the insertion joint within same_rs_insertion (m), the revolute ones within same_rs_rotation.
bool sameRobotState(const robot::JointVector& a, const robot::JointVector& b,
                    const ExecutorParams& p);

// Which branch Algorithm 2 took.
enum class HandoffCorrection {
  kOriginalPath,  // SameNdl and SameRS: the original handoff path
  kReplanned,     // ReplanHandoffPath at the observed pose (hq_temp)
  kFallback,      // the original grasp path plus a new release path
  kFailure,
};
const char* toString(HandoffCorrection c);

// Algorithm 2, CorrectHandoff: fills new_path unless kFailure.
HandoffCorrection correctHandoff(ExecutionContext& ctx, const planning::HybridState& ideal,
                                 const planning::HybridState& target, const Segment& original,
                                 motion::HandoffPlan& new_path, ExecutionResult& result);

}  // namespace needlebench::execution
