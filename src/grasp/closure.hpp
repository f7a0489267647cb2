// Closing the jaws on the needle through the physics, and classifying what the pads found.
//
// A closure is secure (both pads press on the wire with enough force, away from the jaw tip and
// from the needle's ends: the grasp lock engages), insecure (pads on the wire but too near the
// jaw tip or a needle end: held by friction only, no lock), or missed (a pad found no wire).
#pragma once

#include <string>

#include "grasp/grasp_set.hpp"
#include "sim/world.hpp"

namespace needlebench::grasp {

struct ClosureThresholds {
  double min_normal_force = 0.02;             // N, on each pad
  double min_depth_from_jaw_tip = 0.001;      // m: a wire nearer the jaw tip is insecure
  double min_distance_to_needle_end = 0.002;  // m of arc from the tip or base: insecure
  double close_command = -0.2;  // rad jaw target while squeezing (the torque limit bounds force)
  double open_command = 0.6;    // rad jaw opening for approach and release
  double close_time = 0.25;     // s allowed for the jaws to close and the contacts to settle
  double open_time = 0.15;      // s allowed for the jaws to open
};

enum class ClosureKind { kSecure, kInsecure, kMissed };
const char* toString(ClosureKind kind);

struct ClosureReport {
  ClosureKind kind = ClosureKind::kMissed;
  int segment = -1;               // needle segment between the pads (most force)
  double depth_from_jaw_tip = 0;  // m, measured from the contacts
  double arc_angle = 0;           // rad, measured grasp point on the needle
  double distance_to_end = 0;     // m of arc
  double squeeze = 0;             // N, smaller of the two pads' total normal force
  std::string reason;
};

// Closes `arm`'s jaws (stepping the world), inspects the pad contacts and, when secure, locks
// the grasp at the current relative pose.
ClosureReport closeJaws(sim::World& world, int arm, const GraspSet& grasps,
                        const ClosureThresholds& thresholds);

// Releases the lock and opens the jaws (stepping the world).
void openJaws(sim::World& world, int arm, const ClosureThresholds& thresholds);

}  // namespace needlebench::grasp
