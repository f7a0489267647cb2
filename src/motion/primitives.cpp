#include "motion/primitives.hpp"

#include <algorithm>
#include <cmath>

namespace needlebench::motion {
namespace {

using geometry::Pose;
using geometry::Vec3;

Pose alongJaws(double distance) {
  Pose t = Pose::Identity();
  t.translation() = Vec3(0.0, 0.0, distance);
  return t;
}

constexpr double kInsertionSample = 0.001;  // m
constexpr double kRotationSample = 0.02;    // rad

double maxJump(const robot::JointVector& a, const robot::JointVector& b) {
  return (a - b).cwiseAbs().maxCoeff();
}

MotionFailure fromIk(robot::IkStatus s) {
  return s == robot::IkStatus::kOutOfLimits ? MotionFailure::kJointLimits
                                            : MotionFailure::kUnreachable;
}

}  // namespace

const char* toString(MotionFailure f) {
  switch (f) {
    case MotionFailure::kNone:
      return "none";
    case MotionFailure::kUnreachable:
      return "unreachable";
    case MotionFailure::kJointLimits:
      return "joint limits";
    case MotionFailure::kDiscontinuous:
      return "IK discontinuity";
    case MotionFailure::kCollision:
      return "collision";
  }
  return "unknown";
}

ArmSetup makeArmSetup(const sim::SceneSpec& spec, MotionLimits limits) {
  ArmSetup setup;
  setup.limits = limits;
  setup.base = spec.rcm;
  for (int arm = 0; arm < sim::kArms; ++arm) {
    // Park: shaft toward the workspace centre, tip 7 cm from the RCM, wrist straight.
    const Vec3 p = spec.rcm[static_cast<std::size_t>(arm)].inverse() * spec.workspace_centre;
    robot::JointVector q = robot::JointVector::Zero();
    q(0) = std::atan2(p.x(), -p.z());
    q(1) = -std::atan2(p.y(), std::hypot(p.x(), p.z()));
    q(2) = 0.07 + setup.kinematics.geometry().rcm_to_wrist_offset() -
           setup.kinematics.geometry().pitch_to_yaw();
    setup.park[static_cast<std::size_t>(arm)] = q;
  }
  return setup;
}

robot::IkResult solveTip(const ArmSetup& setup, int arm, const Pose& world_tip,
                         const robot::JointVector& hint) {
  robot::IkResult ik = setup.kinematics.inverse(
      setup.base[static_cast<std::size_t>(arm)].inverse() * world_tip, hint);
  if (ik.ok() && ik.q(2) < setup.min_insertion) ik.status = robot::IkStatus::kOutOfLimits;
  return ik;
}

std::vector<int> sampleOrder(int n, CheckOrder order) {
  std::vector<int> out;
  out.reserve(static_cast<std::size_t>(std::max(n, 0)));
  if (n < 1) return out;
  if (order == CheckOrder::kAlongThePath) {
    for (int k = 1; k <= n; ++k) out.push_back(k);
    return out;
  }
  // Breadth first over the halved intervals: every index in (0, n] exactly once.
  out.push_back(n);
  std::vector<std::pair<int, int>> intervals{{0, n}};
  for (std::size_t i = 0; i < intervals.size(); ++i) {
    const auto [lo, hi] = intervals[i];
    const int mid = lo + (hi - lo) / 2;
    if (mid <= lo) continue;
    out.push_back(mid);
    intervals.emplace_back(lo, mid);
    intervals.emplace_back(mid, hi);
  }
  return out;
}

MotionPlan planCartesian(const ArmSetup& setup, int arm, const robot::JointVector& q_start,
                         const Pose& frame_from, const Pose& frame_to, const Pose& tip_T_frame,
                         CheckContext context, double step_scale) {
  MotionPlan plan;
  const auto dist = geometry::poseError(frame_from, frame_to);
  const double lin = setup.limits.cartesian_step * step_scale;
  const double rot = setup.limits.rotation_step * step_scale;
  const int n =
      std::max(1, static_cast<int>(std::ceil(std::max(dist.position / lin, dist.rotation / rot))));
  const Pose frame_T_tip = tip_T_frame.inverse();
  std::vector<robot::JointVector> waypoints{q_start};
  std::vector<Pose> frames{frame_from};
  robot::JointVector q = q_start;
  const bool in_order = context.order == CheckOrder::kAlongThePath;
  std::optional<MotionCheck> checks;
  if (context.checker) checks.emplace(*context.checker, arm, context.needle_follows_frame);
  const auto collides = [&](int k, std::string& what) {
    context.scene.q[static_cast<std::size_t>(arm)] = waypoints[static_cast<std::size_t>(k)];
    if (context.needle_follows_frame) context.scene.needle = frames[static_cast<std::size_t>(k)];
    return !checks->collisionFree(context.scene, &what);
  };
  for (int k = 1; k <= n; ++k) {
    const Pose frame = geometry::interpolate(frame_from, frame_to, static_cast<double>(k) / n);
    const auto ik = solveTip(setup, arm, frame * frame_T_tip, q);
    if (!ik.ok()) {
      plan.failure = fromIk(ik.status);
      plan.detail = std::string("IK ") + robot::toString(ik.status) + " at step " +
                    std::to_string(k) + "/" + std::to_string(n);
      return plan;
    }
    if (maxJump(ik.q, q) > setup.max_joint_jump * step_scale) {
      plan.failure = MotionFailure::kDiscontinuous;
      plan.detail =
          "joint jump " + std::to_string(maxJump(ik.q, q)) + " at step " + std::to_string(k);
      return plan;
    }
    q = ik.q;
    waypoints.push_back(q);
    frames.push_back(frame);
    std::string what;
    if (context.checker && in_order && collides(k, what)) {
      plan.failure = MotionFailure::kCollision;
      plan.detail = what + " at step " + std::to_string(k);
      return plan;
    }
  }
  if (context.checker && !in_order) {
    // The IK above is sequential (each solution seeds the next); the checks need not be.
    for (const int k : sampleOrder(n, context.order)) {
      std::string what;
      if (collides(k, what)) {
        plan.failure = MotionFailure::kCollision;
        plan.detail = what + " at step " + std::to_string(k);
        return plan;
      }
    }
  }
  plan.trajectory = timeCartesianPath(arm, std::move(waypoints), setup.kinematics, setup.limits);
  return plan;
}

MotionPlan planJointMove(const ArmSetup& setup, int arm, const robot::JointVector& from,
                         const robot::JointVector& to, CheckContext context) {
  MotionPlan plan;
  if (!setup.kinematics.withinLimits(to)) {
    plan.failure = MotionFailure::kJointLimits;
    plan.detail = "joint move target out of limits";
    return plan;
  }
  if (context.checker) {
    // Samples every 1 mm of insertion and 0.02 rad of any revolute joint (about 3 mm at the tool
    // tip for the outer joints, far less for the wrist): a jaw cannot sweep through the wire
    // between two of them (one sample per 2 cm of insertion did let sweeps through).
    double samples = 1.0;
    for (int i = 0; i < robot::kArmJoints; ++i) {
      const double step = i == 2 ? kInsertionSample : kRotationSample;
      samples = std::max(samples, std::abs(to(i) - from(i)) / step);
    }
    const int n = static_cast<int>(std::ceil(samples));
    MotionCheck checks(*context.checker, arm, false);
    for (const int k : sampleOrder(n, context.order)) {
      context.scene.q[static_cast<std::size_t>(arm)] =
          from + (static_cast<double>(k) / n) * (to - from);
      std::string what;
      if (!checks.collisionFree(context.scene, &what)) {
        plan.failure = MotionFailure::kCollision;
        plan.detail = what + " during joint move";
        return plan;
      }
    }
  }
  plan.trajectory = timeJointMove(arm, from, to, setup.limits);
  return plan;
}

namespace {

// Retreat and park of the giving arm, with the other arm (already holding) at q_other.
void planBackOff(const ArmSetup& setup, int giving, const robot::JointVector& q_giving,
                 const robot::JointVector& q_other, const Pose& needle, SceneChecker* checker,
                 HandoffPlan& plan, CheckOrder order = CheckOrder::kAlongThePath) {
  const int other = 1 - giving;
  CheckContext ctx;
  ctx.checker = checker;
  ctx.order = order;
  ctx.scene.q[static_cast<std::size_t>(giving)] = q_giving;
  ctx.scene.q[static_cast<std::size_t>(other)] = q_other;
  ctx.scene.jaw[static_cast<std::size_t>(giving)] = setup.jaw_open;
  ctx.scene.needle = needle;
  // The receiver holds the needle. Backing off along its own jaws, the giver's hand moves straight
  // away from the wire it just let go of (which a believed needle pose off by the calibration
  // error may place inside it); any other way out must keep all of it clear of the needle:
  // blades dragged across it would pull it out of the receiving jaws.
  ctx.scene.touch[static_cast<std::size_t>(other)] = NeedleTouch::kHand;
  ctx.scene.touch[static_cast<std::size_t>(giving)] = NeedleTouch::kHand;
  const Pose tip =
      setup.base[static_cast<std::size_t>(giving)] * setup.kinematics.forward(q_giving);
  MotionPlan retreat = planCartesian(
      setup, giving, q_giving, tip, tip * alongJaws(-setup.pregrasp_offset), Pose::Identity(), ctx);
  ctx.scene.touch[static_cast<std::size_t>(giving)] = NeedleTouch::kNone;
  if (!retreat.ok()) {
    // Backing off along the jaws can run into a wrist limit after a perturbation; pulling the
    // instrument back along its shaft (insertion only) keeps the wrist as it is.
    robot::JointVector back = q_giving;
    back(2) -= setup.pregrasp_offset;
    if (back(2) >= setup.min_insertion) {
      const MotionPlan along_shaft = planJointMove(setup, giving, q_giving, back, ctx);
      if (along_shaft.ok()) retreat = along_shaft;
    }
  }
  if (!retreat.ok()) {
    plan.failure = retreat.failure;
    plan.detail = "retreat: " + retreat.detail;
    return;
  }
  const MotionPlan park = planJointMove(setup, giving, retreat.trajectory.q.back(),
                                        setup.park[static_cast<std::size_t>(giving)], ctx);
  if (!park.ok()) {
    plan.failure = park.failure;
    plan.detail = "park: " + park.detail;
    return;
  }
  plan.retreat = retreat.trajectory;
  plan.to_park = park.trajectory;
}

// How the receiving arm's way to a grasp is checked: the giving arm at q_giving holding the needle
// at `needle`, the receiving jaws open (and off the wire until the approach lets its inserts in).
CheckContext receivingCheck(const ArmSetup& setup, int receiving,
                            const robot::JointVector& q_giving, const Pose& needle,
                            SceneChecker* checker, CheckOrder order = CheckOrder::kAlongThePath) {
  const int giving = 1 - receiving;
  CheckContext ctx;
  ctx.checker = checker;
  ctx.order = order;
  ctx.scene.q[static_cast<std::size_t>(giving)] = q_giving;
  ctx.scene.jaw[static_cast<std::size_t>(receiving)] = setup.jaw_open;
  ctx.scene.needle = needle;
  ctx.scene.touch[static_cast<std::size_t>(giving)] = NeedleTouch::kHand;
  return ctx;
}

}  // namespace

HandoffPlan planHandoff(const ArmSetup& setup, int receiving, const robot::JointVector& q_receiving,
                        const robot::JointVector& q_giving, const Pose& needle,
                        const Pose& needle_T_tip, SceneChecker* checker, CheckOrder order) {
  HandoffPlan plan;
  const int giving = 1 - receiving;
  const Pose tip_grasp = needle * needle_T_tip;
  const Pose tip_pre = tip_grasp * alongJaws(-setup.pregrasp_offset);
  const auto ik_pre = solveTip(setup, receiving, tip_pre, q_receiving);
  if (!ik_pre.ok()) {
    plan.failure = fromIk(ik_pre.status);
    plan.detail = std::string("pre-grasp IK ") + robot::toString(ik_pre.status);
    return plan;
  }
  CheckContext ctx = receivingCheck(setup, receiving, q_giving, needle, checker, order);
  const MotionPlan to_pre = planJointMove(setup, receiving, q_receiving, ik_pre.q, ctx);
  if (!to_pre.ok()) {
    plan.failure = to_pre.failure;
    plan.detail = "to pre-grasp: " + to_pre.detail;
    return plan;
  }
  ctx.scene.touch[static_cast<std::size_t>(receiving)] = NeedleTouch::kJawInserts;
  const MotionPlan approach =
      planCartesian(setup, receiving, ik_pre.q, tip_pre, tip_grasp, Pose::Identity(), ctx);
  if (!approach.ok()) {
    plan.failure = approach.failure;
    plan.detail = "approach: " + approach.detail;
    return plan;
  }
  plan.to_pregrasp = to_pre.trajectory;
  plan.approach = approach.trajectory;
  plan.needle = needle;
  plan.needle_T_tip = needle_T_tip;
  planBackOff(setup, giving, q_giving, approach.trajectory.q.back(), needle, checker, plan, order);
  return plan;
}

bool replanApproach(const ArmSetup& setup, int receiving, const robot::JointVector& q_now,
                    const robot::JointVector& q_giving, SceneChecker* checker, HandoffPlan& plan,
                    std::string* why) {
  const Pose tip_now =
      setup.base[static_cast<std::size_t>(receiving)] * setup.kinematics.forward(q_now);
  const Pose tip_grasp = plan.needle * plan.needle_T_tip;
  const Pose tip_pre = tip_grasp * alongJaws(-setup.pregrasp_offset);
  CheckContext ctx = receivingCheck(setup, receiving, q_giving, plan.needle, checker);
  // The first leg keeps the open jaws off the wire, as the move to the pre-grasp did.
  const MotionPlan to_pre =
      planCartesian(setup, receiving, q_now, tip_now, tip_pre, Pose::Identity(), ctx);
  if (!to_pre.ok()) {
    if (why != nullptr) *why = "to pre-grasp: " + to_pre.detail;
    return false;
  }
  ctx.scene.touch[static_cast<std::size_t>(receiving)] = NeedleTouch::kJawInserts;
  const MotionPlan approach = planCartesian(setup, receiving, to_pre.trajectory.q.back(), tip_pre,
                                            tip_grasp, Pose::Identity(), ctx);
  if (!approach.ok()) {
    if (why != nullptr) *why = "approach: " + approach.detail;
    return false;
  }
  plan.approach = concatenate(to_pre.trajectory, approach.trajectory);
  return true;
}

HandoffPlan planRelease(const ArmSetup& setup, int giving, const robot::JointVector& q_giving,
                        const robot::JointVector& q_other, const Pose& needle,
                        SceneChecker* checker) {
  HandoffPlan plan;
  planBackOff(setup, giving, q_giving, q_other, needle, checker, plan);
  return plan;
}

}  // namespace needlebench::motion
