// Closing the jaws on the needle through the physics, and what the pads found.
//
// Nothing locks the needle: once the jaws close it is held by the pads' squeeze and friction
// alone (sim/physics.hpp). A closure is "held" when both blades press on the wire with at least
// min_normal_force, "missed" otherwise. Whether a held grasp is good enough shows later, in the
// physics: it slips, pivots or drops (grasp/hold.hpp).
#pragma once

#include <string>

#include "grasp/grasp_set.hpp"
#include "sim/world.hpp"

namespace needlebench::grasp {

// The jaw commands and the thresholds that read a closure (YAML section `grasp`).
struct ClosureSettings {
  double min_normal_force = 0.5;  // N on each blade for the wire to count as held
  double close_command = -0.2;    // rad jaw target while squeezing (the torque limit bounds force)
  double open_command = 0.6;      // rad jaw opening for approach and release
  double close_time = 0.3;        // s allowed for the jaws to close and the contacts to settle
  double open_time = 0.15;        // s allowed for the jaws to open
  // The jaw-stop rule that ends a closure: the jaws stand still (on the wire, or fully closed)
  // once their angle has stayed within still_angle of one reading for still_time. In seconds,
  // so the closure ends at the same simulated time whatever the timestep.
  double still_angle = 2e-4;  // rad
  double still_time = 0.02;   // s (20 steps at the default 1 ms timestep)
};

enum class ClosureKind { kHeld, kMissed };
const char* toString(ClosureKind kind);

struct ClosureReport {
  ClosureKind kind = ClosureKind::kMissed;
  int segment = -1;               // needle segment between the pads (most force)
  double depth_from_jaw_tip = 0;  // m, measured from the contacts
  double arc_angle = 0;           // rad, measured grasp point on the needle
  double distance_to_end = 0;     // m of arc to the nearer needle end
  double squeeze = 0;             // N, smaller of the two blades' total normal force
  double settle_time = 0;         // s the closure took
  std::string reason;
};

// Closes `arm`'s jaws, stepping the world until the jaws stop on the wire (or close fully: the
// jaw-stop rule of ClosureSettings) or close_time runs out, and reads the pads' contacts.
ClosureReport closeJaws(sim::World& world, int arm, const GraspSet& grasps,
                        const ClosureSettings& settings);

// Opens the jaws (stepping the world for open_time).
void openJaws(sim::World& world, int arm, const ClosureSettings& settings);

}  // namespace needlebench::grasp
