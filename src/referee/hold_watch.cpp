#include "referee/hold_watch.hpp"

#include <algorithm>

#include "sim/grip.hpp"

namespace needlebench::referee {

HoldWatch::HoldWatch(const grasp::ClosureSettings& closure, const grasp::SlipTolerance& tolerance,
                     const grasp::GraspSet& grasps)
    : closure_(closure), tolerance_(tolerance), grasps_(grasps) {}

void HoldWatch::startHold(const sim::World& world, int arm) {
  reference_[static_cast<std::size_t>(arm)] =
      grasp::captureGrasp(world, arm, grasps_[0].depth, grasps_.jawLength());
  watched_ = arm;
  verdict_ = grasp::HoldVerdict::kHolding;
  slip_ = {};
}

void HoldWatch::endHold(int arm) { reference_[static_cast<std::size_t>(arm)].reset(); }

bool HoldWatch::holds(const sim::World& world, int arm) const {
  return sim::holdsNeedle(world, arm, closure_.min_normal_force);
}

bool HoldWatch::held(const sim::World& world) const { return holds(world, 0) || holds(world, 1); }

bool HoldWatch::check(const sim::World& world) {
  if (watched_ < 0) return verdict_ == grasp::HoldVerdict::kHolding;
  auto& reference = reference_[static_cast<std::size_t>(watched_)];
  if (!reference) startHold(world, watched_);
  // Slip is the grasp moving in the jaws, so it is measured only while those jaws hold the
  // needle. A needle that left them (squeezed out, knocked out) did not slip in them: it is D
  // once no arm has held it for drop_time (issue 29: 163 of 177 needles flung across the room
  // used to count as I).
  const bool watched_holds = holds(world, watched_);
  if (watched_holds) slip_ = grasp::measureSlip(world, *reference);
  const bool held_now = watched_holds || holds(world, 1 - watched_);
  if (held_now) {
    unheld_since_ = -1.0;
    unheld_speed_ = 0.0;
  } else {
    if (unheld_since_ < 0.0) unheld_since_ = world.time() - world.timestep();
    unheld_speed_ = std::max(unheld_speed_, sim::needleSpeed(world));
  }
  verdict_ = grasp::judgeHold(slip_, held_now ? 0.0 : world.time() - unheld_since_, tolerance_);
  return verdict_ == grasp::HoldVerdict::kHolding;
}

motion::StepMonitor HoldWatch::monitor() {
  return [this](const sim::World& w) { return check(w); };
}

}  // namespace needlebench::referee
