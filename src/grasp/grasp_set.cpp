#include "grasp/grasp_set.hpp"

#include <cmath>
#include <cstdio>
#include <stdexcept>

namespace needlebench::grasp {
namespace {
constexpr double kDeg = 3.14159265358979323846 / 180.0;
}

GraspSetSpec GraspSetSpec::paperDefault() {
  GraspSetSpec s;
  for (double a : {30.0, 50.0, 70.0, 90.0, 110.0, 130.0, 150.0}) s.arc_angles.push_back(a * kDeg);
  s.depths = {0.004};
  for (double t : {-30.0, 0.0, 30.0}) s.tilts.push_back(t * kDeg);
  for (double r : {0.0, 90.0, 180.0, 270.0}) s.rolls.push_back(r * kDeg);
  return s;
}

GraspSet::GraspSet(const GraspSetSpec& spec, const geometry::NeedleShape& shape, double jaw_length)
    : shape_(shape), jaw_length_(jaw_length) {
  if (spec.arc_angles.empty() || spec.depths.empty() || spec.tilts.empty() || spec.rolls.empty()) {
    throw std::invalid_argument("grasp set: every parameter needs at least one value");
  }
  for (double a : spec.arc_angles) {
    for (double d : spec.depths) {
      for (double t : spec.tilts) {
        for (double r : spec.rolls) {
          Grasp g;
          g.id = static_cast<int>(grasps_.size());
          g.arc_angle = a;
          g.depth = d;
          g.tilt = t;
          g.roll = r;
          grasps_.push_back(g);
        }
      }
    }
  }
}

geometry::Pose GraspSet::tipToWire(const Grasp& g) const {
  return geometry::makePose(geometry::Vec3(0.0, 0.0, jaw_length_ - g.depth),
                            geometry::rotationAboutAxis(geometry::Vec3::UnitY(), g.tilt));
}

geometry::Pose GraspSet::graspPointFrame(const Grasp& g) const {
  return geometry::arcFrame(shape_, g.arc_angle);
}

geometry::Pose GraspSet::needleToTip(const Grasp& g) const {
  const geometry::Pose wire =
      graspPointFrame(g) *
      geometry::makePose(geometry::Vec3::Zero(),
                         geometry::rotationAboutAxis(geometry::Vec3::UnitX(), g.roll));
  return wire * tipToWire(g).inverse();
}

std::string describe(const Grasp& g) {
  char buf[128];
  std::snprintf(buf, sizeof(buf),
                "grasp %d (arc %.0f deg, depth %.1f mm, tilt %.0f deg, roll %.0f deg)", g.id,
                g.arc_angle / kDeg, g.depth * 1e3, g.tilt / kDeg, g.roll / kDeg);
  return buf;
}

}  // namespace needlebench::grasp
