// Shared pieces of the executors: what they observe, the original plan as joint trajectories,
// and running a handoff with the perturbation injected at the release.
#pragma once

#include <optional>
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
// Observes the needle through ctx.tracker with `arm` as the holding arm. With `planned_grasp`
// (the grasp the plan says `arm` holds), the tracker's prior is where that grasp puts the needle
// from the arm's joint readings and nominal kinematics. A lost track is re-observed per
// ctx.tracking_retry; when every attempt is lost this throws TrackingLost.
Observation observe(ExecutionContext& ctx, int arm,
                    std::optional<int> planned_grasp = std::nullopt);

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

// How a handoff treats the giving arm's way back to park once it has let go.
enum class RetreatPolicy {
  kAsPlanned,            // the open-loop baseline: the plan, whatever the needle did
  kCheckObservedNeedle,  // checked against the observed needle, replanned if it would hit it
};

// After a release: checks the giving arm's planned park against the observed needle (held by the
// other arm) and, when it would hit it, replaces it with a straight joint move from where the
// giving arm is now (when that one is clear).
enum class ParkCheck { kClear, kReplanned, kNoClearPark };
ParkCheck recheckPark(ExecutionContext& ctx, int giving, motion::HandoffPlan& plan);

// Runs a handoff plan in the physics, with the perturbation injected at the release, the grasps
// watched for slip and drop, and the needle's motion in the receiving jaws recorded. After the
// plan's last segment (`last_segment`) the giving arm stays backed off instead of parking.
ExecutionStatus runHandoff(ExecutionContext& ctx, const motion::HandoffPlan& plan, int receiving,
                           bool last_handoff, bool last_segment, RetreatPolicy retreat,
                           ExecutionResult& result);

// Runs a transfer trajectory of the holding arm with the hold watch on. The watch must have been
// armed for the segment (beginSegment).
ExecutionStatus runTransferTrajectory(ExecutionContext& ctx, const motion::JointTrajectory& t,
                                      ExecutionResult& result);

// Arms the hold watch on `holding_arm` at the start of a segment.
void beginSegment(ExecutionContext& ctx, int holding_arm);

// I or D when the hold watch stopped a motion (detail filled), kCompleted otherwise.
ExecutionStatus watchStatus(ExecutionContext& ctx, ExecutionResult& result);

// kDropped unless `arm` holds the needle.
ExecutionStatus checkHeld(ExecutionContext& ctx, int arm, ExecutionResult& result);

std::string format(const char* fmt, double a, double b = 0.0, double c = 0.0);

}  // namespace needlebench::execution
