#include "execution/lpc.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>

#include "util/timing.hpp"

namespace needlebench::execution {
namespace {

using geometry::Pose;
using planning::HybridState;

using util::secondsSince;

HandoffCorrection correctHandoffUntimed(ExecutionContext& ctx, const HybridState& ideal,
                                        const HybridState& target, const Segment& original,
                                        motion::HandoffPlan& new_path, ExecutionResult& result);

bool originalGraspPathValid(ExecutionContext& ctx, const Segment& original, const Observation& obs,
                            int giving, int receiving) {
  motion::SceneConfiguration c;
  c.q[static_cast<std::size_t>(giving)] = obs.q;
  c.needle = obs.needle;
  c.jaw[static_cast<std::size_t>(receiving)] = ctx.arms().jaw_open;
  c.touch[static_cast<std::size_t>(giving)] = motion::NeedleTouch::kHand;
  for (const auto* traj : {&original.handoff.to_pregrasp, &original.handoff.approach}) {
    c.touch[static_cast<std::size_t>(receiving)] = traj == &original.handoff.approach
                                                       ? motion::NeedleTouch::kJawInserts
                                                       : motion::NeedleTouch::kNone;
    for (const auto& q : traj->q) {
      c.q[static_cast<std::size_t>(receiving)] = q;
      if (!ctx.collisionFree(c)) return false;
    }
  }
  return true;
}

}  // namespace

bool sameRobotState(const robot::JointVector& a, const robot::JointVector& b,
                    const ExecutorParams& p) {
  for (int i = 0; i < robot::kArmJoints; ++i) {
    const double tolerance = i == 2 ? p.same_rs_insertion : p.same_rs_rotation;
    if (!(std::abs(a(i) - b(i)) < tolerance)) return false;
  }
  return true;
}

const char* toString(HandoffCorrection c) {
  switch (c) {
    case HandoffCorrection::kOriginalPath:
      return "original path";
    case HandoffCorrection::kReplanned:
      return "replanned";
    case HandoffCorrection::kFallback:
      return "original grasp path + new release path";
    case HandoffCorrection::kFailure:
      return "failure";
  }
  return "failure";
}

// Algorithm 1. Returns Succeeded (true) or Failure (false).
bool correctTransfer(ExecutionContext& ctx, const HybridState& target, bool target_is_goal,
                     ExecutionResult& result) {
  const int arm = target.arm;
  const ExecutorParams& p = ctx.params();
  for (int it = 0; it < p.max_iterations; ++it) {
    const Observation obs = ctx.observe(arm, target.grasp);
    if (samePose(obs.needle, target.needle, p)) return true;
    // CalcCartesianPath, keeping only its first step of bounded length.
    const auto err = geometry::poseError(obs.needle, target.needle);
    const double s = std::min({1.0, p.step_length / std::max(err.position, 1e-12),
                               p.step_rotation / std::max(err.rotation, 1e-12)});
    const Pose next = geometry::interpolate(obs.needle, target.needle, s);
    const auto t0 = std::chrono::steady_clock::now();
    const motion::MotionPlan step =
        ctx.planTransfer(arm, obs.q, obs.needle, next, obs.tip_T_needle, ctx.joints(otherArm(arm)),
                         ctx.jaw(otherArm(arm)));
    result.replanning_time += secondsSince(t0);
    if (!step.ok()) {
      ctx.log("CorrectTransfer: step invalid (" + step.detail + "), " +
              (target_is_goal ? "Failure (target is the goal)" : "Succeeded"));
      return !target_is_goal;
    }
    ctx.log(format("CorrectTransfer: step %.2f mm / %.3f rad", 1e3 * s * err.position,
                   s * err.rotation));
    ++result.corrections;
    // A slip or drop stops the step; the caller reads the hold watch.
    if (ctx.follow(step.trajectory, result) != ExecutionStatus::kCompleted) return false;
  }
  const Observation obs = ctx.observe(arm, target.grasp);
  const bool close = samePose(obs.needle, target.needle, p);
  ctx.log(std::string("CorrectTransfer: iteration limit, ") +
          (close || !target_is_goal ? "Succeeded" : "Failure"));
  return close || !target_is_goal;
}

// Algorithm 2. Fills new_path; returns false on Failure.
HandoffCorrection correctHandoff(ExecutionContext& ctx, const HybridState& ideal,
                                 const HybridState& target, const Segment& original,
                                 motion::HandoffPlan& new_path, ExecutionResult& result) {
  // Everything here is planning (nothing moves): it all counts as correction planning time.
  const auto t0 = std::chrono::steady_clock::now();
  const HandoffCorrection c = correctHandoffUntimed(ctx, ideal, target, original, new_path, result);
  result.replanning_time += secondsSince(t0);
  return c;
}

namespace {
HandoffCorrection correctHandoffUntimed(ExecutionContext& ctx, const HybridState& ideal,
                                        const HybridState& target, const Segment& original,
                                        motion::HandoffPlan& new_path, ExecutionResult& result) {
  const int giving = ideal.arm;
  const int receiving = target.arm;
  const Observation obs = ctx.observe(giving, ideal.grasp);
  const bool same_needle = samePose(obs.needle, target.needle, ctx.params());
  const bool same_rs = sameRobotState(obs.q, original.q_holding, ctx.params());
  if (same_needle && same_rs) {
    ctx.log("CorrectHandoff: SameNdl and SameRS, original path");
    new_path = original.handoff;
    return HandoffCorrection::kOriginalPath;
  }
  // hq_temp: the target's arm and grasp at the observed needle pose.
  new_path = ctx.planHandoff(receiving, ctx.joints(receiving), obs.q, obs.needle,
                             ctx.graspTransform(target.grasp));
  if (new_path.ok()) {
    ctx.log("CorrectHandoff: replanned handoff at the observed pose");
    ++result.corrections;
    return HandoffCorrection::kReplanned;
  }
  ctx.log("CorrectHandoff: ReplanHandoffPath failed (" + new_path.detail + ")");
  // Fallback: the original grasp path, if still valid with the observed needle, and a new
  // release path for the giving arm.
  if (!originalGraspPathValid(ctx, original, obs, giving, receiving)) {
    result.detail = "original grasp path invalid at the observed pose";
    return HandoffCorrection::kFailure;
  }
  const motion::HandoffPlan release =
      ctx.planRelease(giving, obs.q, original.handoff.approach.q.back(), obs.needle);
  if (!release.ok()) {
    result.detail = "GenerateNewReleasePath failed: " + release.detail;
    return HandoffCorrection::kFailure;
  }
  new_path = original.handoff;
  new_path.retreat = release.retreat;
  new_path.to_park = release.to_park;
  ctx.log("CorrectHandoff: original grasp path + new release path");
  ++result.corrections;
  return HandoffCorrection::kFallback;
}

}  // namespace

}  // namespace needlebench::execution
