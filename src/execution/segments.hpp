// Shared pieces of the executors: what they observe, the original plan as joint trajectories,
// and running a handoff with the perturbation injected at the release.
#pragma once

#include <string>
#include <vector>

#include "execution/executor.hpp"

namespace needlebench::execution {

// What the executor believes: the tracked needle pose and, from the arm's own joint readings,
// the grasp that pose implies.
struct Observation {
  geometry::Pose needle;
  geometry::Pose tip_T_needle;
  robot::JointVector q;
};
Observation observe(ExecutionContext& ctx, int arm);

// Both within (epsilon_position, epsilon_rotation).
bool samePose(const geometry::Pose& a, const geometry::Pose& b, const ExecutorParams& p);

// One planned segment turned into joint trajectories: what the original plan would execute.
struct Segment {
  planning::Primitive primitive = planning::Primitive::kTransfer;
  robot::JointVector q_holding;  // holding arm's joints at the segment's start state (ideal)
  motion::MotionPlan transfer;
  motion::HandoffPlan handoff;
};

// Builds the original joint trajectories of a plan, chaining joint values from q_holding.
bool buildSegments(const planning::HybridPath& plan, ExecutionContext& ctx,
                   robot::JointVector q_holding, std::vector<Segment>& out, std::string& why);

// True when no handoff follows segment k.
bool isLastHandoff(const planning::HybridPath& plan, std::size_t k);

// Runs a handoff plan in the physics, with the perturbation injected at the release.
ExecutionStatus runHandoff(ExecutionContext& ctx, const motion::HandoffPlan& plan, int receiving,
                           bool last_handoff, ExecutionResult& result);

ExecutionStatus runTransferTrajectory(ExecutionContext& ctx, const motion::JointTrajectory& t);

// kDropped unless `arm` holds the needle.
ExecutionStatus checkHeld(ExecutionContext& ctx, int arm, ExecutionResult& result);

std::string format(const char* fmt, double a, double b = 0.0, double c = 0.0);

}  // namespace needlebench::execution
