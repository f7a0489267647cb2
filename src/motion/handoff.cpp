#include "motion/handoff.hpp"

#include <algorithm>
#include <cmath>

#include <mujoco/mujoco.h>

#include "sim/grip.hpp"

namespace needlebench::motion {

double touchingJawAngle(const grasp::GraspSet& grasps, double depth) {
  const double lever = grasps.jawLength() - depth;
  return 2.0 * std::asin(std::min(1.0, grasps.shape().wire_radius / lever));
}

bool placeHeldNeedle(sim::World& world, const ArmSetup& setup, const grasp::GraspSet& grasps,
                     const grasp::ClosureSettings& closure, int arm, const grasp::Grasp& g,
                     const geometry::Pose& needle, std::string* why) {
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
  world.setJawAngle(other, 0.0);
  world.forward();
  // The needle where the true jaws hold it with grasp g.
  world.setNeedlePose(world.toolTipPose(arm) * grasps.needleToTip(g).inverse());
  world.straightenNeedle();
  world.forward();
  const grasp::ClosureReport report = grasp::closeJaws(world, arm, grasps, closure);
  if (report.kind != grasp::ClosureKind::kHeld) {
    if (why) *why = "start closure: " + report.reason;
    return false;
  }
  return true;
}

namespace {

// The arc angle of the point between `arm`'s jaws at the wire's nominal depth, on the needle.
double nominalGraspArc(const sim::World& world, int arm, const grasp::GraspSet& grasps) {
  const grasp::GraspReference ref =
      grasp::captureGrasp(world, arm, grasps[0].depth, grasps.jawLength());
  return std::atan2(ref.grasp_point.y(), ref.grasp_point.x());
}

geometry::Pose tipTNeedle(const sim::World& world, int arm) {
  return world.toolTipPose(arm).inverse() * world.needlePose();
}

}  // namespace

grasp::AxisSplit snapNow(const sim::World& world, int receiving, const HandoffResult& result,
                         const grasp::GraspSet& grasps) {
  return grasp::splitRelativeMotion(result.closed_tip_T_needle, tipTNeedle(world, receiving),
                                    grasps.shape(), result.grasp_arc_angle);
}

void runHandoff(sim::World& world, const ArmSetup& setup, HandoffPlan plan, int receiving,
                const grasp::GraspSet& grasps, const grasp::ClosureSettings& closure,
                const HandoffHooks& hooks, HandoffResult& result) {
  result = HandoffResult{};
  const int giving = 1 - receiving;
  auto watch = [&](int holding) -> StepMonitor {
    if (!hooks.monitor) return {};
    return [&hooks, holding](const sim::World& w) { return hooks.monitor(w, holding); };
  };
  world.setJawTarget(receiving, closure.open_command);
  if (!execute(world, plan.to_pregrasp, setup.limits, watch(giving))) {
    result.stopped = true;
    return;
  }
  if (hooks.at_pregrasp) hooks.at_pregrasp(world, plan);
  if (!execute(world, plan.approach, setup.limits, watch(giving))) {
    result.stopped = true;
    return;
  }
  const geometry::Pose world_before = world.needlePose();
  const geometry::Pose jaws_before = tipTNeedle(world, receiving);
  result.closure = grasp::closeJaws(world, receiving, grasps, closure);
  result.closed = true;
  result.closed_tip_T_needle = tipTNeedle(world, receiving);
  result.grasp_arc_angle = result.closure.kind == grasp::ClosureKind::kHeld
                               ? result.closure.arc_angle
                               : nominalGraspArc(world, receiving, grasps);
  result.closure_in_jaws = grasp::splitRelativeMotion(jaws_before, result.closed_tip_T_needle,
                                                      grasps.shape(), result.grasp_arc_angle);
  result.closure_in_world = grasp::splitRelativeMotion(world_before, world.needlePose(),
                                                       grasps.shape(), result.grasp_arc_angle);
  if (result.closure.kind != grasp::ClosureKind::kHeld) return;
  if (hooks.before_giver_opens) hooks.before_giver_opens(world);
  result.giver_opened = true;
  grasp::openJaws(world, giving, closure);
  if (!execute(world, plan.retreat, setup.limits, watch(receiving))) {
    result.stopped = true;
    result.snap = snapNow(world, receiving, result, grasps);
    return;
  }
  if (hooks.after_release) hooks.after_release(world, result.closure);
  result.snap = snapNow(world, receiving, result, grasps);
  if (!hooks.park_giver) {
    result.released = true;
    return;
  }
  if (hooks.before_park) hooks.before_park(world, plan);
  world.setJawTarget(giving, 0.0);
  if (!execute(world, plan.to_park, setup.limits, watch(receiving))) {
    result.stopped = true;
    return;
  }
  result.released = true;
}

HandoffResult runHandoff(sim::World& world, const ArmSetup& setup, HandoffPlan plan, int receiving,
                         const grasp::GraspSet& grasps, const grasp::ClosureSettings& closure,
                         const HandoffHooks& hooks) {
  HandoffResult result;
  runHandoff(world, setup, std::move(plan), receiving, grasps, closure, hooks, result);
  return result;
}

PadFrame padFrame(const sim::World& world, int arm, const geometry::Vec3& point) {
  PadFrame f;
  f.normal = world.toolTipPose(arm).linear().col(1);
  const geometry::Pose needle = world.needlePose();
  const geometry::Vec3 local = needle.inverse() * point;
  const double phi = std::atan2(local.y(), local.x());
  const geometry::Vec3 tangent =
      needle.linear() * geometry::Vec3(-std::sin(phi), std::cos(phi), 0.0);
  f.wire = (tangent - tangent.dot(f.normal) * f.normal).normalized();
  f.out_of_plane = f.wire.cross(f.normal);
  return f;
}

AppliedPerturbation perturbNeedle(sim::World& world, int holding_arm,
                                  const uncertainty::Perturbation& p,
                                  uncertainty::PerturbationHold hold) {
  AppliedPerturbation applied;
  applied.drawn = std::abs(p.angle);
  const geometry::Pose needle = world.needlePose();
  geometry::Vec3 axis = p.world_axis.normalized();
  if (hold == uncertainty::PerturbationHold::kContact) {
    const geometry::Vec3 o = padFrame(world, holding_arm, p.point).out_of_plane;
    const double along = axis.dot(o);
    applied.axis_tilt = std::asin(std::min(1.0, std::abs(along)));
    const geometry::Vec3 held = axis - along * o;
    // An axis straight out of the pad plane has nothing to hold: heldAxes never draws one.
    if (held.norm() < 1e-9) return applied;
    axis = held.normalized();
  }
  const double angle = p.angle;
  auto attach = [&] {
    if (hold == uncertainty::PerturbationHold::kAttach) world.attachNeedle(holding_arm);
  };
  if (angle == 0.0) {
    attach();
    return applied;
  }
  const auto& blades = world.index().arm[static_cast<std::size_t>(holding_arm)].blade_geoms;
  auto isInsert = [&](int geom) {
    for (const auto& b : blades) {
      if (std::find(b.begin(), b.end(), geom) != b.end()) return true;
    }
    return false;
  };
  // Returns the geom the needle overlaps at fraction s of the rotation (-1: none).
  auto obstacle = [&](double s) {
    world.setNeedlePose(geometry::rotateAboutWorldAxis(needle, p.point, axis, s * angle));
    world.forward();
    const mjData* d = world.data();
    const auto& segment_of = world.index().geom_segment;
    for (int i = 0; i < d->ncon; ++i) {
      const mjContact& c = d->contact[i];
      const bool g1 = segment_of[static_cast<std::size_t>(c.geom1)] >= 0;
      const bool g2 = segment_of[static_cast<std::size_t>(c.geom2)] >= 0;
      if (g1 == g2) continue;
      const int other = g1 ? c.geom2 : c.geom1;
      if (!isInsert(other) && c.dist < 0.0) return other;
    }
    return -1;
  };
  double free_fraction = 1.0;
  const int hit = obstacle(1.0);
  if (hit >= 0) {
    applied.stopped_by = mj_id2name(world.model(), mjOBJ_GEOM, hit);
    double lo = 0.0, hi = 1.0;
    for (int k = 0; k < 10; ++k) {
      const double mid = 0.5 * (lo + hi);
      (obstacle(mid) >= 0 ? hi : lo) = mid;
    }
    free_fraction = lo;
    obstacle(free_fraction);
  }
  applied.applied = free_fraction * std::abs(angle);
  attach();
  return applied;
}

}  // namespace needlebench::motion
