// The referee's watch on the grasp that holds the needle: its slip in the jaws, measured against
// a reference taken when that hold began and only while those jaws hold the needle, and whether
// any arm still holds it.
//
// A hold begins at the start of the trial (the start arm's grasp), when a release hands the
// needle to the receiving arm (its reference taken after the injection: neither the release's
// snap nor the injected perturbation is slip), or when the watch first measures an arm that has
// no hold yet (the first step of a handoff's retreat, a re-grasp). It ends when that arm lets the
// needle go. Nothing the executor does resets it: the executor chooses no arm and no reference.
// The drop window runs on across holds: D is "no arm held the needle for drop_time".
// A needle attached to the jaws (perturbation.hold: attach) is held by construction
// (sim::holdsNeedle); its slip is measured against the attached pose.
#pragma once

#include <array>
#include <optional>

#include "grasp/closure.hpp"
#include "grasp/grasp_set.hpp"
#include "grasp/hold.hpp"
#include "motion/trajectory.hpp"
#include "sim/world.hpp"

namespace needlebench::referee {

class HoldWatch {
 public:
  HoldWatch(const grasp::ClosureSettings& closure, const grasp::SlipTolerance& tolerance,
            const grasp::GraspSet& grasps);
  // A new hold of `arm` from its grasp as it is now (the drop window is kept); the watch then
  // measures `arm`.
  void startHold(const sim::World& world, int arm);
  // `arm` let the needle go: its hold ended (the next hold of `arm` takes a new reference).
  void endHold(int arm);
  // The watch now measures `arm` (a handoff's receiving arm as the giver opens). Its hold keeps
  // its reference; an arm without one gets it at the next check.
  void watch(int arm) { watched_ = arm; }
  // One physics step's check of the watched arm; false once its grasp slipped or the needle
  // dropped.
  bool check(const sim::World& world);
  // Whether an arm holds the needle now (both blades press with min_normal_force).
  bool held(const sim::World& world) const;
  bool holds(const sim::World& world, int arm) const;
  const grasp::SlipTolerance& tolerance() const { return tolerance_; }
  motion::StepMonitor monitor();
  grasp::HoldVerdict verdict() const { return verdict_; }
  const grasp::Slip& slip() const { return slip_; }
  int watchedArm() const { return watched_; }
  // The needle's fastest speed (m/s, its centre of mass) since no arm held it; 0 while held.
  double unheldSpeed() const { return unheld_speed_; }
  // Faster than this, a needle that left the jaws was ejected, not dropped: it would reach
  // 0.2 m/s falling for the 20 ms drop window, and the jaws open and close at ~0.04 m/s at the
  // wire (GripPhysics::jaw_speed times ~10 mm).
  static constexpr double kEjectionSpeed = 0.3;  // m/s

 private:
  const grasp::ClosureSettings& closure_;
  grasp::SlipTolerance tolerance_;
  const grasp::GraspSet& grasps_;
  std::array<std::optional<grasp::GraspReference>, sim::kArms> reference_;
  int watched_ = -1;
  grasp::HoldVerdict verdict_ = grasp::HoldVerdict::kHolding;
  grasp::Slip slip_;
  double unheld_since_ = -1.0;  // s (simulated) when the needle was last held by no arm; -1: held
  double unheld_speed_ = 0.0;   // m/s, see unheldSpeed()
};

}  // namespace needlebench::referee
