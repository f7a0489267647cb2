// Contact inspection between the jaws and the needle, and the grasp lock: the idiom of AMBF and
// the dVRK simulators. A weld between the arm's distal wrist link and one needle segment, set at
// their *current* relative pose, holds a grasped needle without relying on friction of a
// 0.8 mm wire. While locked, that arm's pads stop colliding with the needle so that a physically
// applied perturbation (which moves the needle inside the jaws) does not fight the contacts.
// State lives in the World's own mjModel copy (eq_active, eq_data, geom_contype in MuJoCo 2.2).
#pragma once

#include <array>
#include <optional>
#include <vector>

#include "geometry/pose.hpp"
#include "sim/world.hpp"

namespace needlebench::sim {

struct PadContact {
  int segment = -1;
  double normal_force = 0.0;  // N
  geometry::Vec3 position;    // world, contact point
};

// Contacts of each jaw pad (0, 1) of `arm` with needle segments, from the current mjData.
std::array<std::vector<PadContact>, 2> jawNeedleContacts(const World& world, int arm);

// Activates the weld between `arm`'s yaw link and `segment` at their current relative pose.
void lockGrasp(World& world, int arm, int segment);
// Deactivates any lock of `arm` and restores its pads' collisions.
void releaseGrasp(World& world, int arm);
std::optional<int> lockedSegment(const World& world, int arm);
// Re-anchors an active lock at the current relative pose (after the needle was teleported).
void relockAtCurrentPose(World& world, int arm);

}  // namespace needlebench::sim
