// Geometry of a circular suture needle in its own frame, independent of the physics.
//
// Needle frame: origin at the centre of the circle, the needle lies in the x-y plane, the arc
// runs counter-clockwise about +z from the base (swage end, angle 0) to the tip (angle `arc`).
#pragma once

#include "geometry/pose.hpp"

namespace needlebench::geometry {

struct NeedleShape {
  double radius = 0.0125;               // m, circle radius (the paper's planner used 12.5 mm)
  double arc = 3.14159265358979323846;  // rad, 180 degrees
  double wire_radius = 0.0004;          // m, 0.8 mm steel wire
  int segments = 10;                    // capsules in the simulated elastic chain
};

// Frame at the point of the arc at angle phi (0 = base, arc = tip):
//   x = T_p, tangent toward the tip;  y = inward radial (toward the centre, -R_p);
//   z = Z_p, normal to the needle plane (the paper's "vertical" axis).
Pose arcFrame(const NeedleShape& shape, double phi);

// Arc length (m) from the point at phi to the nearer end of the needle.
double distanceToNearestEnd(const NeedleShape& shape, double phi);

}  // namespace needlebench::geometry
