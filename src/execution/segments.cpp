#include "execution/segments.hpp"

namespace needlebench::execution {
using geometry::Pose;
using planning::HybridPath;
using planning::HybridState;
using planning::Primitive;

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
      seg.transfer = ctx.planTransfer(s.arm, q_holding, s.needle, t.needle,
                                      ctx.graspTransform(s.grasp).inverse(),
                                      ctx.arms().park[static_cast<std::size_t>(otherArm(s.arm))]);
      if (!seg.transfer.ok()) {
        why = "segment " + std::to_string(k) + " transfer: " + seg.transfer.detail;
        return false;
      }
      q_holding = seg.transfer.trajectory.q.back();
    } else {
      seg.handoff = ctx.planHandoff(t.arm, ctx.arms().park[static_cast<std::size_t>(t.arm)],
                                    q_holding, s.needle, ctx.graspTransform(t.grasp));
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

void beginSegment(ExecutionContext& ctx, int holding_arm) { ctx.holdWith(holding_arm); }

ParkCheck recheckPark(ExecutionContext& ctx, int giving, motion::HandoffPlan& plan) {
  const int receiving = otherArm(giving);
  const Observation obs = ctx.observe(receiving);
  motion::SceneConfiguration scene;
  scene.q[static_cast<std::size_t>(receiving)] = obs.q;
  scene.needle = obs.needle;
  scene.touch[static_cast<std::size_t>(receiving)] = motion::NeedleTouch::kHand;
  bool clear = true;
  for (const auto& q : plan.to_park.q) {
    scene.q[static_cast<std::size_t>(giving)] = q;
    if (!ctx.collisionFree(scene)) {
      clear = false;
      break;
    }
  }
  if (clear) return ParkCheck::kClear;
  const motion::MotionPlan park = ctx.planJointMove(
      giving, ctx.joints(giving), ctx.arms().park[static_cast<std::size_t>(giving)], scene);
  if (!park.ok()) {
    ctx.log("park would hit the observed needle; no clear straight park (" + park.detail +
            "), parking as planned");
    return ParkCheck::kNoClearPark;
  }
  ctx.log("park would hit the observed needle: replanned from here");
  plan.to_park = park.trajectory;
  return ParkCheck::kReplanned;
}

}  // namespace needlebench::execution
