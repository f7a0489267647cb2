#include "execution/segments.hpp"

#include <cstdio>

#include "execution/observation.hpp"
#include "sim/grip.hpp"

namespace needlebench::execution {
namespace {
int otherArm(int arm) { return 1 - arm; }
}  // namespace

using geometry::Pose;
using planning::HybridPath;
using planning::HybridState;
using planning::Primitive;

std::string format(const char* fmt, double a, double b, double c) {
  char buf[256];
  std::snprintf(buf, sizeof(buf), fmt, a, b, c);
  return buf;
}

Observation observe(ExecutionContext& ctx, int arm, std::optional<int> planned_grasp) {
  TrackingHint hint;
  const Pose believed_tip = ctx.setup.base[static_cast<std::size_t>(arm)] *
                            ctx.setup.kinematics.forward(ctx.world.armJoints(arm));
  if (planned_grasp) {
    hint.prior = believed_tip * ctx.validity.graspTransform(*planned_grasp).inverse();
  }
  hint.holding_arm = arm;
  hint.holding_tip = believed_tip;
  // While waiting for a lost track the arms hold their last commands.
  const RetriedObservation r = observeWithRetries(
      ctx.tracker, ctx.world, hint, ctx.tracking_retry,
      [&ctx](int steps) { ctx.world.step(steps); }, &ctx.log);
  if (ctx.on_observation) ctx.on_observation(r.observation);
  if (r.observation.lost) {
    const std::string why = lostTrackReason(r);
    ctx.log.add(ctx.world, why);
    throw TrackingLost(why);
  }
  Observation o;
  o.q = ctx.world.armJoints(arm);
  o.needle = r.observation.needle;
  const Pose tip =
      ctx.setup.base[static_cast<std::size_t>(arm)] * ctx.setup.kinematics.forward(o.q);
  o.tip_T_needle = tip.inverse() * o.needle;
  return o;
}

bool samePose(const Pose& a, const Pose& b, const ExecutorParams& p) {
  const auto e = geometry::poseError(a, b);
  return e.position < p.epsilon_position && e.rotation < p.epsilon_rotation;
}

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
      check.scene.touch[static_cast<std::size_t>(s.arm)] = motion::NeedleTouch::kHand;
      check.needle_follows_frame = true;
      seg.transfer = motion::planCartesian(ctx.setup, s.arm, q_holding, s.needle, t.needle,
                                           ctx.validity.graspTransform(s.grasp).inverse(), check);
      if (!seg.transfer.ok()) {
        why = "segment " + std::to_string(k) + " transfer: " + seg.transfer.detail;
        return false;
      }
      q_holding = seg.transfer.trajectory.q.back();
    } else {
      seg.handoff = motion::planHandoff(
          ctx.setup, t.arm, ctx.setup.park[static_cast<std::size_t>(t.arm)], q_holding, s.needle,
          ctx.validity.graspTransform(t.grasp), &ctx.validity.checker());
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

void beginSegment(ExecutionContext& ctx, int holding_arm) { ctx.watch.arm(ctx.world, holding_arm); }

ExecutionStatus watchStatus(ExecutionContext& ctx, ExecutionResult& result) {
  const int arm = ctx.watch.holdingArm();
  switch (ctx.watch.verdict()) {
    case grasp::HoldVerdict::kHolding:
      return ExecutionStatus::kCompleted;
    case grasp::HoldVerdict::kSlipped: {
      const std::string against = sim::otherNeedleContacts(ctx.world, arm);
      result.detail = "PSM" + std::to_string(arm + 1) +
                      format("'s grasp slipped %.2f mm / %.3f rad", 1e3 * ctx.watch.slip().position,
                             ctx.watch.slip().rotation) +
                      (against.empty() ? "" : " (the needle touches " + against + ")");
    }
      ctx.log.add(ctx.world, result.detail);
      return ExecutionStatus::kInsecureGrasp;
    case grasp::HoldVerdict::kDropped:
      result.detail = "needle dropped: neither jaw holds it";
      ctx.log.add(ctx.world, result.detail);
      return ExecutionStatus::kDropped;
  }
  return ExecutionStatus::kCompleted;
}

ParkCheck recheckPark(ExecutionContext& ctx, int giving, motion::HandoffPlan& plan) {
  const int receiving = otherArm(giving);
  const Observation obs = observe(ctx, receiving);
  motion::CheckContext check;
  check.checker = &ctx.validity.checker();
  check.scene.q[static_cast<std::size_t>(receiving)] = obs.q;
  check.scene.needle = obs.needle;
  check.scene.touch[static_cast<std::size_t>(receiving)] = motion::NeedleTouch::kHand;
  bool clear = true;
  for (const auto& q : plan.to_park.q) {
    check.scene.q[static_cast<std::size_t>(giving)] = q;
    if (!ctx.validity.checker().collisionFree(check.scene)) {
      clear = false;
      break;
    }
  }
  if (clear) return ParkCheck::kClear;
  const motion::MotionPlan park =
      motion::planJointMove(ctx.setup, giving, ctx.world.armJoints(giving),
                            ctx.setup.park[static_cast<std::size_t>(giving)], check);
  if (!park.ok()) {
    ctx.log.add(ctx.world, "park would hit the observed needle; no clear straight park (" +
                               park.detail + "), parking as planned");
    return ParkCheck::kNoClearPark;
  }
  ctx.log.add(ctx.world, "park would hit the observed needle: replanned from here");
  plan.to_park = park.trajectory;
  return ParkCheck::kReplanned;
}

ExecutionStatus runHandoff(ExecutionContext& ctx, const motion::HandoffPlan& plan, int receiving,
                           bool last_handoff, bool last_segment, RetreatPolicy retreat,
                           ExecutionResult& result) {
  const int giving = otherArm(receiving);
  beginSegment(ctx, giving);
  const bool injects = !last_handoff && ctx.perturbation.injects();
  motion::HandoffHooks hooks;
  hooks.park_giver = !last_segment;
  hooks.monitor = [&](const sim::World& w, int holding) { return ctx.watch.check(w, holding); };
  hooks.after_release = [&](sim::World& w, const grasp::ClosureReport& closure) {
    ctx.perturbation.onRelease(w, receiving, ctx.grasps, closure.arc_angle, last_handoff, ctx.log);
    // The receiving grasp is watched from here on: the release and the injection are not slip.
    ctx.watch.arm(w, receiving);
  };
  if (retreat == RetreatPolicy::kCheckObservedNeedle) {
    hooks.before_park = [&](sim::World&, motion::HandoffPlan& p) { recheckPark(ctx, giving, p); };
  }
  const motion::HandoffResult r =
      motion::runHandoff(ctx.world, ctx.setup, plan, receiving, ctx.grasps, ctx.closure, hooks);
  if (r.stopped) return watchStatus(ctx, result);
  ++result.handoffs;
  ctx.log.add(ctx.world, std::string("closure PSM") + std::to_string(receiving + 1) + ": " +
                             grasp::toString(r.closure.kind) +
                             (r.closure.reason.empty() ? "" : " (" + r.closure.reason + ")") +
                             format(", squeeze %.1f N, depth %.2f mm", r.closure.squeeze,
                                    1e3 * r.closure.depth_from_jaw_tip));
  if (r.closure.kind == grasp::ClosureKind::kMissed) {
    result.detail = "missed grasp: " + r.closure.reason;
    return ExecutionStatus::kMissedGrasp;
  }
  result.releases.push_back({result.handoffs, receiving, injects, r.snap});
  ctx.log.add(ctx.world, "release: needle moved " +
                             format("%.4f rad in the receiving jaws (Z_p %.2f, R_p %.2f, ",
                                    r.snap.angle, r.snap.normal, r.snap.radial) +
                             format("T_p %.2f), %.3f mm at the grasp point", r.snap.tangent,
                                    1e3 * r.snap.displacement));
  return ExecutionStatus::kCompleted;
}

ExecutionStatus runTransferTrajectory(ExecutionContext& ctx, const motion::JointTrajectory& t,
                                      ExecutionResult& result) {
  const int holding = ctx.watch.holdingArm();
  if (!motion::execute(ctx.world, t, ctx.setup.limits, ctx.watch.monitor(holding))) {
    return watchStatus(ctx, result);
  }
  return ExecutionStatus::kCompleted;
}

ExecutionStatus checkHeld(ExecutionContext& ctx, int arm, ExecutionResult& result) {
  if (!sim::holdsNeedle(ctx.world, arm, ctx.closure.min_normal_force)) {
    result.detail = "needle not held by PSM" + std::to_string(arm + 1);
    return ExecutionStatus::kDropped;
  }
  return ExecutionStatus::kCompleted;
}

}  // namespace needlebench::execution
