#include "lpc_retry.hpp"

#include <memory>
#include <string>
#include <vector>

#include "execution/lpc.hpp"
#include "execution/segments.hpp"

namespace needlebench::examples {
namespace {

using execution::ExecutionResult;
using execution::ExecutionStatus;
using planning::HybridState;
using planning::Primitive;

ExecutionResult failed(ExecutionResult r, ExecutionStatus s, const std::string& detail) {
  r.status = s;
  r.detail = detail;
  return r;
}

}  // namespace

ExecutionResult LpcRetryExecutor::run(const planning::HybridPath& plan,
                                      execution::ExecutionContext& ctx) {
  ExecutionResult result;
  std::vector<execution::Segment> original;
  std::string why;
  if (!execution::buildSegments(plan, ctx, ctx.joints(plan.states.front().arm), original, why)) {
    return failed(result, ExecutionStatus::kCorrectionFailed,
                  "original plan not executable: " + why);
  }
  const std::size_t n = original.size();
  for (std::size_t k = 0; k < n; ++k) {
    const HybridState& ideal = plan.states[k];
    const HybridState& target = plan.states[k + 1];
    const bool target_is_goal = k + 1 == n;
    ctx.workingToward(static_cast<int>(k + 1), target);
    if (original[k].primitive == Primitive::kHandoff) {
      // Algorithm 2, then the handoff; a missed closure is observed again and retried.
      motion::HandoffPlan path;
      if (execution::correctHandoff(ctx, ideal, target, original[k], path, result) ==
          execution::HandoffCorrection::kFailure) {
        return failed(result, ExecutionStatus::kCorrectionFailed,
                      "CorrectHandoff failed: " + result.detail);
      }
      const bool last = execution::isLastHandoff(plan, k);
      ExecutionStatus st = ctx.runHandoff(path, target.arm, last, target_is_goal,
                                          execution::RetreatPolicy::kCheckObservedNeedle, result);
      for (int attempt = 1; st == ExecutionStatus::kMissedGrasp && attempt <= retries_; ++attempt) {
        // The giving arm still holds the needle; the receiving jaws closed on nothing. Plan a
        // new handoff at the needle as observed now, from where the receiving arm is.
        const execution::Observation obs = ctx.observe(ideal.arm, ideal.grasp);
        const motion::HandoffPlan retry =
            ctx.planHandoff(target.arm, ctx.joints(target.arm), obs.q, obs.needle,
                            ctx.graspTransform(target.grasp));
        ctx.log("lpc_retry: missed grasp, retry " + std::to_string(attempt) + " of " +
                std::to_string(retries_) +
                (retry.ok() ? "" : ": no handoff plannable (" + retry.detail + ")"));
        if (!retry.ok()) break;
        ++result.corrections;
        st = ctx.runHandoff(retry, target.arm, last, target_is_goal,
                            execution::RetreatPolicy::kCheckObservedNeedle, result);
      }
      if (st != ExecutionStatus::kCompleted) return failed(result, st, result.detail);
    }
    // Algorithm 1 toward the target (after a handoff: Algorithm 3's lines 12-16).
    ctx.holdWith(target.arm);
    const bool ok = execution::correctTransfer(ctx, target, target_is_goal, result);
    const ExecutionStatus watched = ctx.watchStatus(result);
    if (watched != ExecutionStatus::kCompleted) return failed(result, watched, result.detail);
    if (!ok && target_is_goal) {
      return failed(result, ExecutionStatus::kCorrectionFailed, "CorrectTransfer failed");
    }
    if (!ok && original[k].primitive == Primitive::kTransfer) {
      return failed(result, ExecutionStatus::kCorrectionFailed,
                    "CorrectTransfer failed toward the goal");
    }
    const ExecutionStatus held = ctx.checkHeld(target.arm, result);
    if (held != ExecutionStatus::kCompleted) return failed(result, held, result.detail);
  }
  return result;
}

void addLpcRetry(execution::ExecutorRegistry& registry) {
  execution::ExecutorDescription d;
  d.name = "lpc_retry";
  d.summary = "LPC that retries a missed grasp from the needle as observed again";
  d.parameters = execution::commonParameters();
  d.parameters.push_back(execution::ParameterSpec::integer(
      "retries", 1, 0, 5, "handoff attempts after a missed closure"));
  d.make = [](const execution::ExecutorParameters& p, const execution::ExecutorSeed&) {
    return std::make_unique<LpcRetryExecutor>(static_cast<int>(p.integer("retries")));
  };
  registry.add(std::move(d));
}

}  // namespace needlebench::examples
