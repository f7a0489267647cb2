// Running primitives in the physics: placing a held needle at the start of a trial, and
// executing a planned handoff with its jaw closure and release.
#pragma once

#include <functional>
#include <string>

#include "grasp/closure.hpp"
#include "grasp/grasp_set.hpp"
#include "grasp/hold.hpp"
#include "motion/primitives.hpp"
#include "sim/world.hpp"
#include "uncertainty/perturbation.hpp"

namespace needlebench::motion {

// Jaw opening (rad) at which both blades touch a wire at `depth` from the jaw tip.
double touchingJawAngle(const grasp::GraspSet& grasps, double depth);

// Start state of a trial: `arm` at the joints that put its (nominal) tip at needle * g, the
// needle in its true jaws with grasp g, the jaws closed on it through the physics; the other arm
// parked. The paper's trials also begin with the needle already in a gripper. With calibration
// error the true needle is where the true jaws hold it, not at `needle`. Returns false (and
// leaves the world unspecified) when the grasp is not reachable or the closure misses.
bool placeHeldNeedle(sim::World& world, const ArmSetup& setup, const grasp::GraspSet& grasps,
                     const grasp::ClosureSettings& closure, int arm, const grasp::Grasp& g,
                     const geometry::Pose& needle, std::string* why = nullptr);

// What a handoff lets its caller do at its stages.
struct HandoffHooks {
  // After every physics step of a trajectory, told which arm holds the needle then (the giving
  // arm until its jaws open, the receiving arm after); false stops the handoff.
  std::function<bool(const sim::World&, int holding_arm)> monitor;
  // At the pre-grasp, the receiving jaws open beside the needle, before the approach: may
  // replace plan.approach (e.g. planned again through kinematics corrected by a tool
  // localization made there, where the receiving instrument is in view).
  std::function<void(sim::World&, HandoffPlan&)> at_pregrasp;
  // Once the receiving jaws hold the needle, just before the giving jaws open: both arms are
  // still where they were at the grasp (a tracker carrying the needle with the giving jaw hands
  // its estimate over here, not after the retreat has moved that jaw away).
  std::function<void(const sim::World&)> before_giver_opens;
  // Once the giving jaws have let go and backed off the wire (the retreat), before the park:
  // the perturbation injection point. Injected there, the turned needle cannot land inside the
  // giving jaws, which a snap at the very instant of opening would put it in.
  std::function<void(sim::World&, const grasp::ClosureReport&)> after_release;
  // Just before the park: may replace the planned park (e.g. checked against the observed
  // needle).
  std::function<void(sim::World&, HandoffPlan&)> before_park;
  // False when nothing follows the handoff: the giving arm stays backed off, open, instead of
  // spending simulated time on a park that changes nothing.
  bool park_giver = true;
};

struct HandoffResult {
  grasp::ClosureReport closure;
  bool closed = false;        // the receiving jaws reached the grasp and closed (held or missed)
  bool giver_opened = false;  // the giving jaws opened: a release happened
  bool released = false;      // the giving arm let go, retreated and parked
  bool stopped = false;       // the monitor stopped it
  // Arc angle (rad) of the grasp point the motions are split at: the closure's measured one,
  // or, when it missed, the point between the receiving jaws at the wire's nominal depth.
  double grasp_arc_angle = 0;
  // The receiving closure's own re-orientation of the needle, from the jaws at the grasp (end
  // of the approach) to closed: in the receiving jaw frame and in the world.
  grasp::AxisSplit closure_in_jaws;
  grasp::AxisSplit closure_in_world;
  // tip_T_needle of the receiving arm once its jaws closed: the snap's reference.
  geometry::Pose closed_tip_T_needle = geometry::Pose::Identity();
  // How the needle moved in the receiving jaws across the release (the snap): from the closure
  // to after the giving jaws opened, backed off and the release hook ran, or to where the
  // monitor stopped the handoff after the release.
  grasp::AxisSplit snap;
};

// Receiving arm: jaws open, to pre-grasp, approach, close. When the closure holds, the giving
// arm opens its jaws, backs off along them (the retreat) and parks. `result` is filled as the
// handoff goes, so that it tells how far it got when a SimulationError propagates.
void runHandoff(sim::World& world, const ArmSetup& setup, HandoffPlan plan, int receiving,
                const grasp::GraspSet& grasps, const grasp::ClosureSettings& closure,
                const HandoffHooks& hooks, HandoffResult& result);
HandoffResult runHandoff(sim::World& world, const ArmSetup& setup, HandoffPlan plan, int receiving,
                         const grasp::GraspSet& grasps, const grasp::ClosureSettings& closure,
                         const HandoffHooks& hooks = {});

// The snap of a handoff as the world is now: the receiving jaws' tip_T_needle against the one
// recorded at the closure, split at the grasp point.
grasp::AxisSplit snapNow(const sim::World& world, int receiving, const HandoffResult& result,
                         const grasp::GraspSet& grasps);

// The pads of `arm` at the wire point `point` (world): the pad normal (the jaws open along y7),
// the wire's direction in the pad plane (the needle's tangent there, projected) and
// `out_of_plane` = wire x normal, the axis in the pad plane across the wire: a rotation about it
// turns the wire out of the pad plane, which flat pads cannot hold. All unit vectors.
struct PadFrame {
  geometry::Vec3 normal, wire, out_of_plane;
};
PadFrame padFrame(const sim::World& world, int arm, const geometry::Vec3& point);

// An injected perturbation (paper VI-A) applied to a needle held by `holding_arm`, by the full
// drawn angle:
//   hold contact: about the drawn axis projected onto the pad plane (the component along
//     padFrame's out_of_plane removed, the rest renormalised): a pivot about the pad normal
//     and a roll about the wire, which the pads hold. The drawn axis is one the grasp holds
//     (uncertainty::heldAxes: at most kMaxHeldTilt out of the plane), so the projection turns it
//     by axis_tilt <= 30 deg, and by a few mrad at the grasp set's rolls.
//   hold attach: about the drawn axis itself; then the needle is attached to the jaws at the
//     perturbed pose (sim::World::attachNeedle) until they next open.
// A rotation that would put the needle through anything but the holding jaws' inserts (the
// jaw's own clevis, the other arm, the table) stops where it first touches, as a snapping needle
// does (bisection on the angle), in both holds. Returns what was applied.
struct AppliedPerturbation {
  double drawn = 0;        // rad, the drawn angle (magnitude)
  double applied = 0;      // rad, the realised rotation (magnitude): `drawn` unless stopped
  double axis_tilt = 0;    // rad, the drawn axis out of the pad plane (hold contact; 0: attach)
  std::string stopped_by;  // geom the needle would have gone through ("" when free)
};
AppliedPerturbation perturbNeedle(sim::World& world, int holding_arm,
                                  const uncertainty::Perturbation& perturbation,
                                  uncertainty::PerturbationHold hold);

}  // namespace needlebench::motion
