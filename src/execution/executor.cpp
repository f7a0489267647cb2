#include "execution/executor.hpp"

#include <chrono>
#include <cstdio>

#include "execution/lpc.hpp"
#include "execution/registry.hpp"
#include "execution/segments.hpp"
#include "sim/grip.hpp"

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
          result.replanning_time +=
              std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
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

void EventLog::add(const sim::World& world, std::string text) {
  add(world.time(), std::move(text));
}

void EventLog::add(double time, std::string text) { events_.push_back({time, std::move(text)}); }

const char* toString(PerturbationMode mode) {
  return mode == PerturbationMode::kPhysical ? "physical" : "injected";
}

PerturbationInjector::PerturbationInjector(const uncertainty::PerturbationSpec& spec,
                                           PerturbationMode mode, util::Rng& rng)
    : spec_(spec), mode_(mode), rng_(rng) {
  spec_.validate();
}

void PerturbationInjector::onRelease(sim::World& world, int holding_arm,
                                     const grasp::GraspSet& grasps, double grasp_arc_angle,
                                     bool last_handoff, EventLog& log) {
  if (!injects() || last_handoff) return;
  const Pose needle = world.needlePose();
  const Pose frame = needle * geometry::arcFrame(grasps.shape(), grasp_arc_angle);
  const bool contact = spec_.hold == uncertainty::PerturbationHold::kContact;
  const uncertainty::AxisMask held =
      contact ? uncertainty::heldAxes(
                    frame, motion::padFrame(world, holding_arm, frame.translation()).out_of_plane)
              : uncertainty::kAllAxes;
  const uncertainty::Perturbation p = uncertainty::drawPerturbation(spec_, frame, rng_, held);
  const motion::AppliedPerturbation applied =
      motion::perturbNeedle(world, holding_arm, p, spec_.hold);
  drawn_.push_back(p);
  applied_.push_back(applied);
  ++count_;
  if (p.none_held) {
    log.add(world, "perturbation: no axis the receiving grasp holds has a positive weight");
    return;
  }
  log.add(
      world,
      std::string("perturbation about ") + uncertainty::toString(p.axis) +
          format(" axis, %.4f rad drawn: %.4f rad applied", p.angle, applied.applied) +
          (contact
               ? format(" (pad plane, axis turned %.4f rad into it)", applied.axis_tilt)
               : std::string(" (attached to PSM") + std::to_string(holding_arm + 1) + "'s jaws)") +
          (applied.stopped_by.empty() ? ""
                                      : "; stopped where the needle meets " + applied.stopped_by));
}

HoldWatch::HoldWatch(const grasp::ClosureSettings& closure, const grasp::SlipTolerance& tolerance,
                     const grasp::GraspSet& grasps)
    : closure_(closure), tolerance_(tolerance), grasps_(grasps) {}

void HoldWatch::arm(const sim::World& world, int holding_arm) {
  reference_ = grasp::captureGrasp(world, holding_arm, grasps_[0].depth, grasps_.jawLength());
  verdict_ = grasp::HoldVerdict::kHolding;
  slip_ = {};
}

bool HoldWatch::held(const sim::World& world) const {
  return sim::holdsNeedle(world, 0, closure_.min_normal_force) ||
         sim::holdsNeedle(world, 1, closure_.min_normal_force);
}

bool HoldWatch::check(const sim::World& world, int holding_arm) {
  if (holding_arm != reference_.arm) arm(world, holding_arm);
  slip_ = grasp::measureSlip(world, reference_);
  const bool held_now = held(world);
  if (held_now) {
    unheld_since_ = -1.0;
  } else if (unheld_since_ < 0.0) {
    unheld_since_ = world.time() - world.timestep();
  }
  verdict_ = grasp::judgeHold(slip_, held_now ? 0.0 : world.time() - unheld_since_, tolerance_);
  return verdict_ == grasp::HoldVerdict::kHolding;
}

motion::StepMonitor HoldWatch::monitor(int holding_arm) {
  return [this, holding_arm](const sim::World& w) { return check(w, holding_arm); };
}

std::unique_ptr<Executor> makeOpenLoopExecutor() { return std::make_unique<OpenLoopExecutor>(); }
std::unique_ptr<Executor> makeLpcExecutor(const ReobservePolicy& reobserve) {
  return std::make_unique<LpcExecutor>(reobserve);
}
std::unique_ptr<Executor> makeGlobalReplanExecutor() {
  return std::make_unique<GlobalReplanExecutor>();
}

}  // namespace needlebench::execution
