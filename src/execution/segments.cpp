#include "execution/segments.hpp"

#include <cstdio>

#include "sim/grasp_lock.hpp"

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

Observation observe(ExecutionContext& ctx, int arm) {
  Observation o;
  o.q = ctx.world.armJoints(arm);
  o.needle = ctx.tracker.observe(ctx.world);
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
      check.scene.holding[static_cast<std::size_t>(s.arm)] = true;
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

ExecutionStatus runHandoff(ExecutionContext& ctx, const motion::HandoffPlan& plan, int receiving,
                           bool last_handoff, ExecutionResult& result) {
  const motion::HandoffResult r =
      motion::runHandoff(ctx.world, ctx.setup, plan, receiving, ctx.grasps, ctx.thresholds,
                         [&](sim::World& w, const grasp::ClosureReport& closure) {
                           ctx.perturbation.onRelease(w, receiving, ctx.grasps, closure.arc_angle,
                                                      last_handoff, ctx.log);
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

ExecutionStatus checkHeld(ExecutionContext& ctx, int arm, ExecutionResult& result) {
  if (!sim::lockedSegment(ctx.world, arm)) {
    result.detail = "needle not held by PSM" + std::to_string(arm + 1);
    return ExecutionStatus::kDropped;
  }
  return ExecutionStatus::kCompleted;
}

}  // namespace needlebench::execution
