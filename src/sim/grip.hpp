// What an arm's jaws do to the needle, read from MuJoCo's contacts. Nothing here holds the
// needle: the pads' contact forces and friction do (sim/physics.hpp). This is how the rest of
// needlebench asks whether, where and how hard a jaw grips the wire.
#pragma once

#include <array>
#include <string>
#include <vector>

#include "geometry/pose.hpp"
#include "sim/world.hpp"

namespace needlebench::sim {

struct PadContact {
  int segment = -1;           // needle segment touched
  double normal_force = 0.0;  // N
  double penetration = 0.0;   // m, > 0 when the geoms overlap
  geometry::Vec3 position;    // world, contact point
};

// The contacts of each blade (0, 1) of an arm with the needle.
struct Grip {
  std::array<std::vector<PadContact>, 2> blade;
  // Total normal force of each blade on the wire; the grip's squeeze is the smaller one.
  double bladeForce(int b) const;
  double squeeze() const;
  // Force-weighted centre of all contact points (world); zero when there is no contact.
  geometry::Vec3 centre() const;
  // Segment carrying the most normal force; -1 without contact.
  int mainSegment() const;
  // Largest penetration of a blade into the wire (m).
  double maxPenetration() const;
};

Grip readGrip(const World& world, int arm);

// Names of the geoms touching the needle other than `arm`'s jaw inserts ("" when none), e.g.
// "psm2_shaft, table": what else the needle is pushing against.
std::string otherNeedleContacts(const World& world, int arm);

// The arm holds the needle: both blades press on the wire with at least `min_force` each, or
// the needle is attached to its jaws (World::attachNeedle; the pads' contacts are off then).
bool holdsNeedle(const World& world, int arm, double min_force);

// The speed (m/s) of the needle's centre of mass, from the velocities of the last mj_forward (a
// step's start): what the referee calls an ejection when no jaw holds it.
double needleSpeed(const World& world);

}  // namespace needlebench::sim
