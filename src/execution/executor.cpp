#include "execution/executor.hpp"

#include <chrono>
#include <cstdio>

#include "sim/grasp_lock.hpp"

namespace needlebench::execution {
namespace {

using geometry::Pose;
using planning::HybridPath;
using planning::HybridState;
using planning::Primitive;

std::string fmt(const char* format, double a, double b = 0.0, double c = 0.0) {
  char buf[256];
  std::snprintf(buf, sizeof(buf), format, a, b, c);
  return buf;
}

// What the executor believes: the tracked needle pose and, from the arm's own joint readings,
// the grasp that pose implies.
struct Observation {
  Pose needle;
  Pose tip_T_needle;
  robot::JointVector q;
};

Observation observe(ExecutionContext& ctx, int arm) {
  Observation o;
  o.q = ctx.world.armJoints(arm);
  o.needle = ctx.tracker.observe(ctx.world);
  const Pose tip = ctx.setup.base[static_cast<std::size_t>(arm)] * ctx.setup.kinematics.forward(o.q);
  o.tip_T_needle = tip.inverse() * o.needle;
  return o;
}

bool samePose(const Pose& a, const Pose& b, const ExecutorParams& p) {
  const auto e = geometry::poseError(a, b);
  return e.position < p.epsilon_position && e.rotation < p.epsilon_rotation;
}

int otherArm(int arm) { return 1 - arm; }

// One planned segment turned into joint trajectories: what the original plan would execute.
struct Segment {
  Primitive primitive = Primitive::kTransfer;
  robot::JointVector q_holding;  // holding arm's joints at the segment's start state (ideal)
  motion::MotionPlan transfer;
  motion::HandoffPlan handoff;
};

// Builds the original joint trajectories of a plan, chaining joint values from q_holding.
bool buildSegments(const HybridPath& plan, ExecutionContext& ctx, robot::JointVector q_holding,
                   std::vector<Segment>& out, std::string& why) {
  out.clear();
  for (std::size_t k = 0; k + 1 < plan.states.size(); ++k) {
    const HybridState& s = plan.states[k];
    const HybridState& t = plan.states[k + 1];
    Segment seg;
    seg.primitive = plan.primitives[k];
    seg.q_holding = q_holding;
    if (seg.primitive == Primitive::kTransfer) {
      motion::CheckContext check;
      check.checker = &ctx.validity.checker();
      check.scene.q[static_cast<std::size_t>(otherArm(s.arm))] =
          ctx.setup.park[static_cast<std::size_t>(otherArm(s.arm))];
      check.scene.pads_on_needle[static_cast<std::size_t>(s.arm)] = true;
      check.needle_follows_frame = true;
      seg.transfer = motion::planCartesian(ctx.setup, s.arm, q_holding, s.needle, t.needle,
                                           ctx.validity.graspTransform(s.grasp).inverse(), check);
      if (!seg.transfer.ok()) {
        why = "segment " + std::to_string(k) + " transfer: " + seg.transfer.detail;
        return false;
      }
      q_holding = seg.transfer.trajectory.q.back();
    } else {
      seg.handoff = motion::planHandoff(ctx.setup, t.arm, ctx.setup.park[static_cast<std::size_t>(t.arm)],
                                        q_holding, s.needle, ctx.validity.graspTransform(t.grasp),
                                        &ctx.validity.checker());
      if (!seg.handoff.ok()) {
        why = "segment " + std::to_string(k) + " handoff: " + seg.handoff.detail;
        return false;
      }
      q_holding = seg.handoff.approach.q.back();
    }
    out.push_back(std::move(seg));
  }
  return true;
}

bool isLastHandoff(const HybridPath& plan, std::size_t k) {
  for (std::size_t j = k + 1; j < plan.primitives.size(); ++j) {
    if (plan.primitives[j] == Primitive::kHandoff) return false;
  }
  return true;
}

// Runs a handoff plan in the physics, with the perturbation injected at the release.
ExecutionStatus runHandoff(ExecutionContext& ctx, const motion::HandoffPlan& plan, int receiving,
                           bool last_handoff, ExecutionResult& result) {
  const motion::HandoffResult r = motion::runHandoff(
      ctx.world, ctx.setup, plan, receiving, ctx.grasps, ctx.thresholds,
      [&](sim::World& w, const grasp::ClosureReport& closure) {
        ctx.perturbation.onRelease(w, receiving, ctx.grasps, closure.arc_angle, last_handoff,
                                   ctx.log);
      });
  ++result.handoffs;
  ctx.log.add(ctx.world, std::string("closure PSM") + std::to_string(receiving + 1) + ": " +
                             grasp::toString(r.closure.kind) +
                             (r.closure.reason.empty() ? "" : " (" + r.closure.reason + ")"));
  switch (r.closure.kind) {
    case grasp::ClosureKind::kMissed:
      result.detail = "missed grasp: " + r.closure.reason;
      return ExecutionStatus::kMissedGrasp;
    case grasp::ClosureKind::kInsecure:
      result.detail = "insecure grasp: " + r.closure.reason;
      return ExecutionStatus::kInsecureGrasp;
    case grasp::ClosureKind::kSecure:
      break;
  }
  return ExecutionStatus::kCompleted;
}

ExecutionStatus runTransferTrajectory(ExecutionContext& ctx, const motion::JointTrajectory& t) {
  motion::execute(ctx.world, t, ctx.setup.limits);
  return ExecutionStatus::kCompleted;
}

// Checks that the needle is still held by `arm` after a segment.
ExecutionStatus checkHeld(ExecutionContext& ctx, int arm, ExecutionResult& result) {
  if (!sim::lockedSegment(ctx.world, arm)) {
    result.detail = "needle not held by PSM" + std::to_string(arm + 1);
    return ExecutionStatus::kDropped;
  }
  return ExecutionStatus::kCompleted;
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
    if (!buildSegments(plan, ctx, ctx.world.armJoints(start_arm), segments, why)) {
      result.status = ExecutionStatus::kCorrectionFailed;
      result.detail = "original plan not executable: " + why;
      return result;
    }
    for (std::size_t k = 0; k < segments.size(); ++k) {
      const HybridState& target = plan.states[k + 1];
      if (ctx.on_segment) ctx.on_segment(static_cast<int>(k + 1), target);
      ExecutionStatus st;
      if (segments[k].primitive == Primitive::kTransfer) {
        ctx.log.add(ctx.world, "segment " + std::to_string(k) + ": transfer (original)");
        st = runTransferTrajectory(ctx, segments[k].transfer.trajectory);
      } else {
        ctx.log.add(ctx.world, "segment " + std::to_string(k) + ": handoff to PSM" +
                                   std::to_string(target.arm + 1) + " (original)");
        st = runHandoff(ctx, segments[k].handoff, target.arm, isLastHandoff(plan, k), result);
      }
      if (st == ExecutionStatus::kCompleted) st = checkHeld(ctx, target.arm, result);
      if (st != ExecutionStatus::kCompleted) {
        result.status = st;
        return result;
      }
    }
    return result;
  }
};

// ---------------------------------------------------------------------------------------------
// Local path correction, Algorithms 1-3 of the paper.
class LpcExecutor : public Executor {
 public:
  ExecutionResult run(const HybridPath& plan, ExecutionContext& ctx) override {
    ExecutionResult result;
    std::string why;
    const int start_arm = plan.states.front().arm;
    if (!buildSegments(plan, ctx, ctx.world.armJoints(start_arm), original_, why)) {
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
      if (ctx.on_segment) ctx.on_segment(static_cast<int>(k + 1), target);
      if (original_[k].primitive == Primitive::kTransfer) {
        ctx.log.add(ctx.world, "segment " + std::to_string(k) + ": CorrectTransfer");
        if (!correctTransfer(ctx, target, target_is_goal, result)) {
          return fail(result, ExecutionStatus::kCorrectionFailed, "CorrectTransfer failed toward the goal");
        }
        const ExecutionStatus held = checkHeld(ctx, target.arm, result);
        if (held != ExecutionStatus::kCompleted) return fail(result, held, result.detail);
        continue;
      }
      ctx.log.add(ctx.world, "segment " + std::to_string(k) + ": CorrectHandoff to PSM" +
                                 std::to_string(target.arm + 1));
      motion::HandoffPlan new_path;
      if (!correctHandoff(ctx, ideal, target, original_[k], new_path, result)) {
        return fail(result, ExecutionStatus::kCorrectionFailed, "CorrectHandoff failed: " + result.detail);
      }
      const ExecutionStatus st = runHandoff(ctx, new_path, target.arm, isLastHandoff(plan, k), result);
      if (st != ExecutionStatus::kCompleted) return fail(result, st, result.detail);
      // Lines 12-16: move the needle, now held as planned, back to the target pose.
      if (!correctTransfer(ctx, target, target_is_goal, result) && k + 1 == n) {
        return fail(result, ExecutionStatus::kCorrectionFailed, "final CorrectTransfer failed");
      }
      const ExecutionStatus held = checkHeld(ctx, target.arm, result);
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

  // Algorithm 1. Returns Succeeded (true) or Failure (false).
  static bool correctTransfer(ExecutionContext& ctx, const HybridState& target, bool target_is_goal,
                              ExecutionResult& result) {
    const int arm = target.arm;
    for (int it = 0; it < ctx.params.max_iterations; ++it) {
      const Observation obs = observe(ctx, arm);
      if (samePose(obs.needle, target.needle, ctx.params)) return true;
      // CalcCartesianPath, keeping only its first step of bounded length.
      const auto err = geometry::poseError(obs.needle, target.needle);
      const double s = std::min({1.0, ctx.params.step_length / std::max(err.position, 1e-12),
                                 ctx.params.step_rotation / std::max(err.rotation, 1e-12)});
      const Pose next = geometry::interpolate(obs.needle, target.needle, s);
      motion::CheckContext check;
      check.checker = &ctx.validity.checker();
      check.scene.q[static_cast<std::size_t>(otherArm(arm))] = ctx.world.armJoints(otherArm(arm));
      check.scene.pads_on_needle[static_cast<std::size_t>(arm)] = true;
      check.needle_follows_frame = true;
      const motion::MotionPlan step =
          motion::planCartesian(ctx.setup, arm, obs.q, obs.needle, next, obs.tip_T_needle, check);
      if (!step.ok()) {
        ctx.log.add(ctx.world, "CorrectTransfer: step invalid (" + step.detail + "), " +
                                   (target_is_goal ? "Failure (target is the goal)" : "Succeeded"));
        return !target_is_goal;
      }
      ctx.log.add(ctx.world, fmt("CorrectTransfer: step %.2f mm / %.3f rad", 1e3 * s * err.position,
                                 s * err.rotation));
      motion::execute(ctx.world, step.trajectory, ctx.setup.limits);
      ++result.corrections;
    }
    const Observation obs = observe(ctx, arm);
    const bool close = samePose(obs.needle, target.needle, ctx.params);
    ctx.log.add(ctx.world, std::string("CorrectTransfer: iteration limit, ") +
                               (close || !target_is_goal ? "Succeeded" : "Failure"));
    return close || !target_is_goal;
  }

  // Algorithm 2. Fills new_path; returns false on Failure.
  static bool correctHandoff(ExecutionContext& ctx, const HybridState& ideal,
                             const HybridState& target, const Segment& original,
                             motion::HandoffPlan& new_path, ExecutionResult& result) {
    const int giving = ideal.arm;
    const int receiving = target.arm;
    const Observation obs = observe(ctx, giving);
    const bool same_needle = samePose(obs.needle, target.needle, ctx.params);
    const robot::JointVector dq = (obs.q - original.q_holding).cwiseAbs();
    const bool same_rs = dq.maxCoeff() < ctx.params.epsilon_rotation;
    if (same_needle && same_rs) {
      ctx.log.add(ctx.world, "CorrectHandoff: SameNdl and SameRS, original path");
      new_path = original.handoff;
      return true;
    }
    // hq_temp: the target's arm and grasp at the observed needle pose.
    new_path = motion::planHandoff(ctx.setup, receiving, ctx.world.armJoints(receiving), obs.q,
                                   obs.needle, ctx.validity.graspTransform(target.grasp),
                                   &ctx.validity.checker());
    if (new_path.ok()) {
      ctx.log.add(ctx.world, "CorrectHandoff: replanned handoff at the observed pose");
      ++result.corrections;
      return true;
    }
    ctx.log.add(ctx.world, "CorrectHandoff: ReplanHandoffPath failed (" + new_path.detail + ")");
    // Fallback: the original grasp path, if still valid with the observed needle, and a new
    // release path for the giving arm.
    if (!originalGraspPathValid(ctx, original, obs, giving, receiving)) {
      result.detail = "original grasp path invalid at the observed pose";
      return false;
    }
    const motion::HandoffPlan release =
        motion::planRelease(ctx.setup, giving, obs.q, original.handoff.approach.q.back(),
                            obs.needle, &ctx.validity.checker());
    if (!release.ok()) {
      result.detail = "GenerateNewReleasePath failed: " + release.detail;
      return false;
    }
    new_path = original.handoff;
    new_path.retreat = release.retreat;
    new_path.to_park = release.to_park;
    ctx.log.add(ctx.world, "CorrectHandoff: original grasp path + new release path");
    ++result.corrections;
    return true;
  }

  static bool originalGraspPathValid(ExecutionContext& ctx, const Segment& original,
                                     const Observation& obs, int giving, int receiving) {
    motion::SceneConfiguration c;
    c.q[static_cast<std::size_t>(giving)] = obs.q;
    c.needle = obs.needle;
    c.jaw[static_cast<std::size_t>(receiving)] = ctx.setup.jaw_open;
    c.pads_on_needle[static_cast<std::size_t>(giving)] = true;
    for (const auto* traj : {&original.handoff.to_pregrasp, &original.handoff.approach}) {
      c.pads_on_needle[static_cast<std::size_t>(receiving)] = traj == &original.handoff.approach;
      for (const auto& q : traj->q) {
        c.q[static_cast<std::size_t>(receiving)] = q;
        if (!ctx.validity.checker().collisionFree(c)) return false;
      }
    }
    return true;
  }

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
    if (!buildSegments(plan, ctx, ctx.world.armJoints(plan.states.front().arm), segments, why)) {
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
        const Observation obs = observe(ctx, arm);
        const Pose ideal_grasp = ctx.validity.graspTransform(ideal.grasp);
        const bool off = !samePose(obs.needle, ideal.needle, ctx.params) ||
                         !samePose(obs.tip_T_needle.inverse(), ideal_grasp, ctx.params);
        if (off) {
          if (result.replans >= max_replans) {
            result.status = ExecutionStatus::kCorrectionFailed;
            result.detail = "replanning limit reached";
            return result;
          }
          // Plan from the observed state (its grasp as an extra grasp) to the goal.
          ctx.validity.setExtraGrasp(obs.tip_T_needle.inverse());
          HybridState from{obs.needle, arm, ctx.grasps.size()};
          const auto t0 = std::chrono::steady_clock::now();
          const planning::PlanResult replanned =
              planning::planRegrasp(from, goal, ctx.validity, ctx.planner, *ctx.planner_rng);
          result.replanning_time +=
              std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
          ++result.replans;
          ctx.log.add(ctx.world, "global replan: " + std::string(replanned.solved ? "solved" : replanned.failure) +
                                     fmt(" in %.1f ms", 1e3 * replanned.planning_time));
          if (!replanned.solved ||
              !buildSegments(replanned.path, ctx, obs.q, segments, why)) {
            ctx.validity.setExtraGrasp(std::nullopt);
            result.status = ExecutionStatus::kCorrectionFailed;
            result.detail = replanned.solved ? "replanned path not executable: " + why
                                             : "global replanning failed: " + replanned.failure;
            return result;
          }
          plan = replanned.path;
          k = 0;
          ++result.corrections;
        }
      }
      const HybridState& target = plan.states[k + 1];
      if (ctx.on_segment) ctx.on_segment(static_cast<int>(k + 1), target);
      ExecutionStatus st;
      if (segments[k].primitive == Primitive::kTransfer) {
        ctx.log.add(ctx.world, "segment " + std::to_string(k) + ": transfer");
        st = runTransferTrajectory(ctx, segments[k].transfer.trajectory);
      } else {
        ctx.log.add(ctx.world, "segment " + std::to_string(k) + ": handoff to PSM" +
                                   std::to_string(target.arm + 1));
        st = runHandoff(ctx, segments[k].handoff, target.arm, isLastHandoff(plan, k), result);
      }
      if (st == ExecutionStatus::kCompleted) st = checkHeld(ctx, target.arm, result);
      if (st != ExecutionStatus::kCompleted) {
        ctx.validity.setExtraGrasp(std::nullopt);
        result.status = st;
        return result;
      }
      ++k;
    }
    ctx.validity.setExtraGrasp(std::nullopt);
    return result;
  }
};

}  // namespace

const char* toString(ExecutorType type) {
  switch (type) {
    case ExecutorType::kOpenLoop: return "open_loop";
    case ExecutorType::kLocalPathCorrection: return "lpc";
    case ExecutorType::kGlobalReplanning: return "global_replan";
  }
  return "lpc";
}

void EventLog::add(const sim::World& world, std::string text) {
  events_.push_back({world.time(), std::move(text)});
}

PerturbationInjector::PerturbationInjector(const uncertainty::PerturbationSpec& spec,
                                           util::Rng& rng)
    : spec_(spec), rng_(rng) {
  spec_.validate();
}

void PerturbationInjector::onRelease(sim::World& world, int holding_arm,
                                     const grasp::GraspSet& grasps, double grasp_arc_angle,
                                     bool last_handoff, EventLog& log) {
  if (!spec_.enabled || last_handoff) return;
  const Pose needle = world.needlePose();
  const Pose frame = needle * geometry::arcFrame(grasps.shape(), grasp_arc_angle);
  const uncertainty::Perturbation p = uncertainty::drawPerturbation(spec_, frame, rng_);
  motion::perturbNeedle(world, holding_arm, uncertainty::applyPerturbation(needle, p));
  applied_.push_back(p);
  ++count_;
  log.add(world, std::string("perturbation about ") + uncertainty::toString(p.axis) +
                     fmt(" axis, %.4f rad", p.angle));
}

std::unique_ptr<Executor> makeExecutor(ExecutorType type) {
  switch (type) {
    case ExecutorType::kOpenLoop: return std::make_unique<OpenLoopExecutor>();
    case ExecutorType::kLocalPathCorrection: return std::make_unique<LpcExecutor>();
    case ExecutorType::kGlobalReplanning: return std::make_unique<GlobalReplanExecutor>();
  }
  return std::make_unique<LpcExecutor>();
}

}  // namespace needlebench::execution
