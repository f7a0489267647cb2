// Running primitives in the physics: placing a held needle at the start of a trial, and
// executing a planned handoff with its jaw closure and release.
#pragma once

#include <functional>
#include <string>

#include "grasp/closure.hpp"
#include "grasp/grasp_set.hpp"
#include "motion/primitives.hpp"
#include "sim/world.hpp"

namespace needlebench::motion {

// Jaw opening (rad) at which both blades touch a wire at `depth` from the jaw tip.
double touchingJawAngle(const grasp::GraspSet& grasps, double depth);

// Start state of a trial: the needle at world pose `needle`, held by `arm` with grasp `g`
// (locked at the nominal relative pose), the other arm parked. Constructed, not executed: the
// paper's trials also begin with the needle already in a gripper. Returns false (and leaves the
// world unspecified) when the grasp is not reachable.
bool placeHeldNeedle(sim::World& world, const ArmSetup& setup, const grasp::GraspSet& grasps,
                     int arm, const grasp::Grasp& g, const geometry::Pose& needle,
                     std::string* why = nullptr);

// Runs right after the giving jaws opened, with the receiving closure (the new grasp point).
using ReleaseHook = std::function<void(sim::World&, const grasp::ClosureReport&)>;

struct HandoffResult {
  grasp::ClosureReport closure;
  bool released = false;  // the giving arm let go and parked
};

// Receiving arm: jaws open, to pre-grasp, approach, close (classified). When secure, the giving
// arm opens (then `after_release` runs: the perturbation injection point), retreats and parks.
HandoffResult runHandoff(sim::World& world, const ArmSetup& setup, const HandoffPlan& plan,
                         int receiving, const grasp::GraspSet& grasps,
                         const grasp::ClosureThresholds& thresholds,
                         const ReleaseHook& after_release = {});

}  // namespace needlebench::motion

namespace needlebench::motion {

// Applies a drawn perturbation physically: the needle snaps rigidly (its bend kept) about the
// axis through the grasp point, and the holding arm's lock takes the new relative pose.
void perturbNeedle(sim::World& world, int holding_arm, const geometry::Pose& new_needle_pose);

}  // namespace needlebench::motion
