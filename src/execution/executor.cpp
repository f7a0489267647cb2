#include "execution/executor.hpp"

#include <chrono>
#include <cstdio>

#include "execution/lpc.hpp"
#include "execution/registry.hpp"
#include "execution/segments.hpp"
#include "sim/grip.hpp"
#include "util/timing.hpp"

namespace needlebench::execution {
namespace {

using geometry::Pose;
using planning::HybridPath;
using planning::HybridState;
using planning::Primitive;

// Runs segment k of `plan` with its precomputed trajectories, as planned.
ExecutionStatus runPlannedSegment(ExecutionContext& ctx, const HybridPath& plan,
                                  const std::vector<Segment>& segments, std::size_t k,
                                  RetreatPolicy retreat, ExecutionResult& result) {
  const HybridState& target = plan.states[k + 1];
  ctx.workingToward(static_cast<int>(k + 1), target);
  ExecutionStatus st;
  if (segments[k].primitive == Primitive::kTransfer) {
    ctx.log("segment " + std::to_string(k) + ": transfer as planned");
    ctx.holdWith(target.arm);
    st = ctx.follow(segments[k].transfer.trajectory, result);
  } else {
    ctx.log("segment " + std::to_string(k) + ": handoff to PSM" + std::to_string(target.arm + 1) +
            " as planned");
    st = ctx.runHandoff(segments[k].handoff, target.arm, isLastHandoff(plan, k),
                        k + 1 == segments.size(), retreat, result);
  }
  return st == ExecutionStatus::kCompleted ? ctx.checkHeld(target.arm, result) : st;
}

// ---------------------------------------------------------------------------------------------
// Open loop: the original trajectories, whatever the needle does.
class OpenLoopExecutor : public Executor {
 public:
  ExecutionResult run(const HybridPath& plan, ExecutionContext& ctx) override {
    ExecutionResult result;
    std::vector<Segment> segments;
    std::string why;
    const int start_arm = plan.states.front().arm;
    if (!buildSegments(plan, ctx, ctx.joints(start_arm), segments, why)) {
      result.status = ExecutionStatus::kCorrectionFailed;
      result.detail = "original plan not executable: " + why;
      return result;
    }
    for (std::size_t k = 0; k < segments.size(); ++k) {
      const ExecutionStatus st =
          runPlannedSegment(ctx, plan, segments, k, RetreatPolicy::kAsPlanned, result);
      if (st != ExecutionStatus::kCompleted) {
        result.status = st;
        return result;
      }
    }
    return result;
  }
};

// ---------------------------------------------------------------------------------------------
// Local path correction, Algorithms 1-3 of the paper; with re-observation when asked for
// (execution/reobserve.hpp: the context's looks turn a poorly seen needle into view).
class LpcExecutor : public Executor {
 public:
  explicit LpcExecutor(const ReobservePolicy& reobserve) : reobserve_(reobserve) {}

  ExecutionResult run(const HybridPath& plan, ExecutionContext& ctx) override {
    ExecutionResult result;
    if (reobserve_.enabled) ctx.setReobservation(reobserve_);
    std::string why;
    const int start_arm = plan.states.front().arm;
    if (!buildSegments(plan, ctx, ctx.joints(start_arm), original_, why)) {
      result.status = ExecutionStatus::kCorrectionFailed;
      result.detail = "original plan not executable: " + why;
      return result;
    }
    // Algorithm 3: DualArmNeedleManipulation(PT).
    const std::size_t n = original_.size();
    for (std::size_t k = 0; k < n; ++k) {
      const HybridState& ideal = plan.states[k];
      const HybridState& target = plan.states[k + 1];
      const bool target_is_goal = k + 1 == n;
      ctx.workingToward(static_cast<int>(k + 1), target);
      if (original_[k].primitive == Primitive::kTransfer) {
        ctx.log("segment " + std::to_string(k) + ": CorrectTransfer");
        ctx.holdWith(target.arm);
        const bool ok = correctTransfer(ctx, target, target_is_goal, result);
        const ExecutionStatus watched = ctx.watchStatus(result);
        if (watched != ExecutionStatus::kCompleted) return fail(result, watched, result.detail);
        if (!ok) {
          return fail(result, ExecutionStatus::kCorrectionFailed,
                      "CorrectTransfer failed toward the goal");
        }
        const ExecutionStatus held = ctx.checkHeld(target.arm, result);
        if (held != ExecutionStatus::kCompleted) return fail(result, held, result.detail);
        continue;
      }
      ctx.log("segment " + std::to_string(k) + ": CorrectHandoff to PSM" +
              std::to_string(target.arm + 1));
      motion::HandoffPlan new_path;
      if (correctHandoff(ctx, ideal, target, original_[k], new_path, result) ==
          HandoffCorrection::kFailure) {
        return fail(result, ExecutionStatus::kCorrectionFailed,
                    "CorrectHandoff failed: " + result.detail);
      }
      const ExecutionStatus st =
          ctx.runHandoff(new_path, target.arm, isLastHandoff(plan, k), target_is_goal,
                         RetreatPolicy::kCheckObservedNeedle, result);
      if (st != ExecutionStatus::kCompleted) return fail(result, st, result.detail);
      // Lines 12-16: move the needle, now held as planned, back to the target pose.
      ctx.holdWith(target.arm);
      const bool ok = correctTransfer(ctx, target, target_is_goal, result);
      const ExecutionStatus watched = ctx.watchStatus(result);
      if (watched != ExecutionStatus::kCompleted) return fail(result, watched, result.detail);
      if (!ok && k + 1 == n) {
        return fail(result, ExecutionStatus::kCorrectionFailed, "final CorrectTransfer failed");
      }
      const ExecutionStatus held = ctx.checkHeld(target.arm, result);
      if (held != ExecutionStatus::kCompleted) return fail(result, held, result.detail);
    }
    return result;
  }

 private:
  static ExecutionResult fail(ExecutionResult r, ExecutionStatus s, const std::string& detail) {
    r.status = s;
    r.detail = detail;
    return r;
  }

  ReobservePolicy reobserve_;
  std::vector<Segment> original_;
};

// ---------------------------------------------------------------------------------------------
// Global replanning: on a perturbation, plan the remainder from the observed state to the goal.
class GlobalReplanExecutor : public Executor {
 public:
  ExecutionResult run(const HybridPath& initial, ExecutionContext& ctx) override {
    ExecutionResult result;
    HybridPath plan = initial;
    const HybridState goal = initial.states.back();
    std::vector<Segment> segments;
    std::string why;
    if (!buildSegments(plan, ctx, ctx.joints(plan.states.front().arm), segments, why)) {
      result.status = ExecutionStatus::kCorrectionFailed;
      result.detail = "original plan not executable: " + why;
      return result;
    }
    std::size_t k = 0;
    const int max_replans = 10;
    while (k < segments.size()) {
      const HybridState& ideal = plan.states[k];
      const int arm = ideal.arm;
      if (k > 0) {
        const Observation obs = ctx.observe(arm, ideal.grasp);
        // A perturbation shows as the needle away from the planned pose; the few tenths of a
        // millimetre a closure settles the grasp by do not call for a new plan.
        if (!samePose(obs.needle, ideal.needle, ctx.params())) {
          if (result.replans >= max_replans) {
            result.status = ExecutionStatus::kCorrectionFailed;
            result.detail = "replanning limit reached";
            return result;
          }
          // Plan from the observed state (its grasp as an extra grasp) to the goal.
          HybridState from{obs.needle, arm, ctx.grasps().size()};
          const auto t0 = std::chrono::steady_clock::now();
          const planning::PlanResult replanned = ctx.replan(from, goal, obs.tip_T_needle.inverse());
          result.replanning_time += util::secondsSince(t0);
          ++result.replans;
          const std::string why_start =
              replanned.failure == "invalid start" ? " (" + ctx.whyInvalid(from) + ")" : "";
          ctx.log("global replan: " + std::string(replanned.solved ? "solved" : replanned.failure) +
                  why_start + format(" in %.1f ms", 1e3 * replanned.planning_time));
          if (!replanned.solved || !buildSegments(replanned.path, ctx, obs.q, segments, why)) {
            result.status = ExecutionStatus::kCorrectionFailed;
            result.detail = replanned.solved
                                ? "replanned path not executable: " + why
                                : "global replanning failed: " + replanned.failure + why_start;
            return result;
          }
          plan = replanned.path;
          k = 0;
          ++result.corrections;
        }
      }
      const ExecutionStatus st =
          runPlannedSegment(ctx, plan, segments, k, RetreatPolicy::kCheckObservedNeedle, result);
      if (st != ExecutionStatus::kCompleted) {
        result.status = st;
        return result;
      }
      ++k;
    }
    return result;
  }
};

}  // namespace

std::unique_ptr<Executor> makeOpenLoopExecutor() { return std::make_unique<OpenLoopExecutor>(); }
std::unique_ptr<Executor> makeLpcExecutor(const ReobservePolicy& reobserve) {
  return std::make_unique<LpcExecutor>(reobserve);
}
std::unique_ptr<Executor> makeGlobalReplanExecutor() {
  return std::make_unique<GlobalReplanExecutor>();
}

}  // namespace needlebench::execution
