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
  // Rigid bodies of the simulated elastic chain. 5 (issue 29; 10 before): nv 34 instead of 49,
  // which MuJoCo's dense factorisations reward; each ball joint's stiffness E*I/L follows the
  // longer segment, so the chain bends as much under the same moment, and the surface the jaws
  // and the table meet is drawn on the same 18 deg pieces of arc whatever the count (sim/scene).
  int segments = 5;
};

// Frame at the point of the arc at angle phi (0 = base, arc = tip):
//   x = T_p, tangent toward the tip;  y = inward radial (toward the centre, -R_p);
//   z = Z_p, normal to the needle plane (the paper's "vertical" axis).
Pose arcFrame(const NeedleShape& shape, double phi);

// Arc length (m) from the point at phi to the nearer end of the needle.
double distanceToNearestEnd(const NeedleShape& shape, double phi);

}  // namespace needlebench::geometry
