#include "geometry/needle_arc.hpp"

#include <algorithm>
#include <cmath>

namespace needlebench::geometry {

Pose arcFrame(const NeedleShape& shape, double phi) {
  const double c = std::cos(phi);
  const double s = std::sin(phi);
  Mat3 r;
  r.col(0) = Vec3(-s, c, 0.0);   // tangent
  r.col(1) = Vec3(-c, -s, 0.0);  // inward radial
  r.col(2) = Vec3(0.0, 0.0, 1.0);
  return makePose(Vec3(shape.radius * c, shape.radius * s, 0.0), r);
}

double distanceToNearestEnd(const NeedleShape& shape, double phi) {
  return shape.radius * std::min(phi, shape.arc - phi);
}

}  // namespace needlebench::geometry
