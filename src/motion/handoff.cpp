#include "motion/handoff.hpp"

#include <cmath>

#include "sim/grasp_lock.hpp"

namespace needlebench::motion {

double touchingJawAngle(const grasp::GraspSet& grasps, double depth) {
  const double lever = grasps.jawLength() - depth;
  return 2.0 * std::asin(std::min(1.0, grasps.shape().wire_radius / lever));
}

bool placeHeldNeedle(sim::World& world, const ArmSetup& setup, const grasp::GraspSet& grasps,
                     int arm, const grasp::Grasp& g, const geometry::Pose& needle,
                     std::string* why) {
  const int other = 1 - arm;
  world.reset();
  const auto ik = solveTip(setup, arm, needle * grasps.needleToTip(g),
                           setup.park[static_cast<std::size_t>(arm)]);
  if (!ik.ok()) {
    if (why) *why = std::string("start grasp IK ") + robot::toString(ik.status);
    return false;
  }
  world.setArmJoints(arm, ik.q);
  world.setArmJoints(other, setup.park[static_cast<std::size_t>(other)]);
  world.setJawAngle(arm, touchingJawAngle(grasps, g.depth));
  world.setJawTarget(arm, touchingJawAngle(grasps, g.depth));
  world.setJawAngle(other, 0.0);
  world.setNeedlePose(needle);
  world.straightenNeedle();
  world.forward();
  // Lock the segment under the grasp point at the nominal relative pose.
  const double step = grasps.shape().arc / grasps.shape().segments;
  const int segment = std::min(grasps.shape().segments - 1, static_cast<int>(g.arc_angle / step));
  sim::lockGrasp(world, arm, segment);
  return true;
}

HandoffResult runHandoff(sim::World& world, const ArmSetup& setup, const HandoffPlan& plan,
                         int receiving, const grasp::GraspSet& grasps,
                         const grasp::ClosureThresholds& thresholds,
                         const ReleaseHook& after_release) {
  HandoffResult result;
  const int giving = 1 - receiving;
  world.setJawTarget(receiving, thresholds.open_command);
  execute(world, plan.to_pregrasp, setup.limits);
  execute(world, plan.approach, setup.limits);
  result.closure = grasp::closeJaws(world, receiving, grasps, thresholds);
  if (result.closure.kind != grasp::ClosureKind::kSecure) return result;
  grasp::openJaws(world, giving, thresholds);
  if (after_release) after_release(world, result.closure);
  execute(world, plan.retreat, setup.limits);
  world.setJawTarget(giving, 0.0);
  execute(world, plan.to_park, setup.limits);
  result.released = true;
  return result;
}

}  // namespace needlebench::motion

namespace needlebench::motion {

void perturbNeedle(sim::World& world, int holding_arm, const geometry::Pose& new_needle_pose) {
  world.setNeedlePose(new_needle_pose);
  world.forward();
  sim::relockAtCurrentPose(world, holding_arm);
}

}  // namespace needlebench::motion
