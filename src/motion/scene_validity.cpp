#include "motion/scene_validity.hpp"

#include <cmath>

namespace needlebench::motion {

SceneValidity::SceneValidity(std::shared_ptr<const sim::SceneModel> scene, const ArmSetup& setup,
                             const grasp::GraspSet& grasps, const ValidityOptions& options)
    : setup_(setup),
      grasps_(grasps),
      options_(options),
      checker_(std::make_unique<SceneChecker>(std::move(scene))) {}

bool SceneValidity::inWorkspace(const geometry::Pose& needle) const {
  const geometry::Vec3 d = needle.translation() - options_.workspace_centre;
  return d.cwiseAbs().maxCoeff() <= options_.workspace_half_extent + 1e-12;
}

void SceneValidity::setExtraGrasp(const std::optional<geometry::Pose>& needle_T_tip) {
  extra_ = needle_T_tip;
  if (extra_) {
    // The wire crosses the jaws at z7 = jaw length - depth; take the nominal depth of grasp 0.
    const geometry::Vec3 wire =
        *extra_ * geometry::Vec3(0.0, 0.0, grasps_.jawLength() - grasps_[0].depth);
    extra_arc_ = std::atan2(wire.y(), wire.x());
  }
}

geometry::Pose SceneValidity::graspTransform(int i) const {
  if (i >= grasps_.size()) return *extra_;
  return grasps_.needleToTip(grasps_[i]);
}

double SceneValidity::graspArc(int i) const {
  return i >= grasps_.size() ? extra_arc_ : grasps_[i].arc_angle;
}

robot::IkResult SceneValidity::holdingJoints(const planning::HybridState& s) const {
  return solveTip(setup_, s.arm, s.needle * graspTransform(s.grasp),
                  setup_.park[static_cast<std::size_t>(s.arm)]);
}

bool SceneValidity::stateValid(const planning::HybridState& s) const {
  return whyInvalid(s).empty();
}

std::string SceneValidity::whyInvalid(const planning::HybridState& s) const {
  // The workspace cube bounds where plans take the needle; the observed state a replanning
  // starts from (the only one holding the extra grasp) may lie a perturbation outside it.
  const bool replanning_start = s.grasp >= grasps_.size();
  if (!replanning_start && !inWorkspace(s.needle)) return "needle outside the workspace";
  const auto ik = holdingJoints(s);
  if (!ik.ok()) return std::string("holding arm IK ") + robot::toString(ik.status);
  SceneConfiguration c;
  c.q[static_cast<std::size_t>(s.arm)] = ik.q;
  c.q[static_cast<std::size_t>(1 - s.arm)] = setup_.park[static_cast<std::size_t>(1 - s.arm)];
  c.needle = s.needle;
  c.touch[static_cast<std::size_t>(s.arm)] = NeedleTouch::kHand;
  std::string what;
  if (!checker_->collisionFree(c, &what)) return "collision " + what;
  return "";
}

bool SceneValidity::transferValid(const planning::HybridState& from,
                                  const geometry::Pose& to) const {
  if (!inWorkspace(to)) return false;
  const auto ik = holdingJoints(from);
  if (!ik.ok()) return false;
  CheckContext ctx;
  ctx.checker = checker_.get();
  ctx.scene.q[static_cast<std::size_t>(1 - from.arm)] =
      setup_.park[static_cast<std::size_t>(1 - from.arm)];
  ctx.scene.touch[static_cast<std::size_t>(from.arm)] = NeedleTouch::kHand;
  ctx.needle_follows_frame = true;
  ctx.order = CheckOrder::kCoarseToFine;  // only the verdict is used
  const geometry::Pose tip_T_needle = graspTransform(from.grasp).inverse();
  const MotionPlan plan = planCartesian(setup_, from.arm, ik.q, from.needle, to, tip_T_needle, ctx,
                                        options_.check_step_scale);
  if (!plan.ok()) return false;
  // IK continuity also means the end is where the planner's own IK (from park) would put it:
  // executions start each segment from the configuration the previous one ended in.
  planning::HybridState end = from;
  end.needle = to;
  const auto ik_end = holdingJoints(end);
  return ik_end.ok() &&
         (ik_end.q - plan.trajectory.q.back()).cwiseAbs().maxCoeff() < setup_.max_joint_jump;
}

bool SceneValidity::handoffValid(const planning::HybridState& from, int arm, int grasp) const {
  // A handoff changes arm; it never hands over into the observed (extra) grasp.
  if (arm == from.arm || grasp >= grasps_.size()) return false;
  if (std::abs(graspArc(grasp) - graspArc(from.grasp)) < options_.min_grasp_separation) {
    return false;
  }
  const auto giving = holdingJoints(from);
  if (!giving.ok()) return false;
  // Cheap rejections first: the receiving arm's IK at the grasp and both arms on the needle
  // there. Most candidate handoffs fail here, before the full approach and release are planned.
  planning::HybridState after{from.needle, arm, grasp};
  const auto receiving = holdingJoints(after);
  if (!receiving.ok()) return false;
  SceneConfiguration at_grasp;
  at_grasp.q[static_cast<std::size_t>(from.arm)] = giving.q;
  at_grasp.q[static_cast<std::size_t>(arm)] = receiving.q;
  at_grasp.jaw[static_cast<std::size_t>(arm)] = setup_.jaw_open;  // as at the approach's end
  at_grasp.needle = from.needle;
  at_grasp.touch[static_cast<std::size_t>(from.arm)] = NeedleTouch::kHand;
  at_grasp.touch[static_cast<std::size_t>(arm)] = NeedleTouch::kJawInserts;
  if (!checker_->collisionFree(at_grasp)) return false;
  const HandoffPlan plan =
      planHandoff(setup_, arm, setup_.park[static_cast<std::size_t>(arm)], giving.q, from.needle,
                  graspTransform(grasp), checker_.get(), CheckOrder::kCoarseToFine);
  if (!plan.ok()) return false;
  return (receiving.q - plan.approach.q.back()).cwiseAbs().maxCoeff() < setup_.max_joint_jump;
}

}  // namespace needlebench::motion
