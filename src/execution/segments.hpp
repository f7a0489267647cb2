// Building blocks of the executors, on top of the ExecutionContext: the original plan as joint
// trajectories, and the check of a giving arm's park against the observed needle.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "execution/executor.hpp"
#include "util/format.hpp"

namespace needlebench::execution {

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

// After a release: checks the giving arm's planned park against the observed needle (held by the
// other arm) and, when it would hit it, replaces it with a straight joint move from where the
// giving arm is now (when that one is clear).
enum class ParkCheck { kClear, kReplanned, kNoClearPark };
ParkCheck recheckPark(ExecutionContext& ctx, int giving, motion::HandoffPlan& plan);

// Arms the hold watch on `holding_arm` at the start of a segment (ctx.holdWith).
void beginSegment(ExecutionContext& ctx, int holding_arm);

using util::format;

// The other of the two arms.
inline int otherArm(int arm) { return 1 - arm; }

}  // namespace needlebench::execution
