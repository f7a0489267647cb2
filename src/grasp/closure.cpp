#include "grasp/closure.hpp"

#include <algorithm>
#include <cmath>

#include "sim/grip.hpp"

namespace needlebench::grasp {
namespace {
constexpr double kTwoPi = 6.283185307179586;
}  // namespace

const char* toString(ClosureKind kind) { return kind == ClosureKind::kHeld ? "held" : "missed"; }

ClosureReport closeJaws(sim::World& world, int arm, const GraspSet& grasps,
                        const ClosureSettings& settings) {
  world.setJawTarget(arm, settings.close_command);
  const double t0 = world.time();
  const int max_steps = static_cast<int>(std::ceil(settings.close_time / world.timestep()));
  // Step until the jaws stand still (on the wire, or fully closed), then read the contacts.
  // Half a step of slack: still_time is met at the step that reaches it, not one later.
  const double still_after = settings.still_time - 0.5 * world.timestep();
  double reference = world.jawAngle(arm);
  double still_since = world.time();  // when the jaws were last at `reference`
  for (int k = 0; k < max_steps; ++k) {
    world.step();
    if (std::abs(world.jawAngle(arm) - reference) < settings.still_angle) {
      if (world.time() - still_since >= still_after) break;
    } else {
      reference = world.jawAngle(arm);
      still_since = world.time();
    }
  }

  ClosureReport report;
  report.settle_time = world.time() - t0;
  const sim::Grip grip = sim::readGrip(world, arm);
  report.squeeze = grip.squeeze();
  if (report.squeeze < settings.min_normal_force) {
    report.kind = ClosureKind::kMissed;
    report.reason =
        "no wire between both blades (squeeze " + std::to_string(report.squeeze) + " N)";
    return report;
  }
  report.kind = ClosureKind::kHeld;
  report.segment = grip.mainSegment();
  const geometry::Vec3 centre = grip.centre();
  report.depth_from_jaw_tip = grasps.jawLength() - (world.toolTipPose(arm).inverse() * centre).z();
  const geometry::Vec3 in_needle = world.needlePose().inverse() * centre;
  report.arc_angle = std::atan2(in_needle.y(), in_needle.x());
  if (report.arc_angle < -0.5 * (kTwoPi - grasps.shape().arc)) report.arc_angle += kTwoPi;
  report.distance_to_end = geometry::distanceToNearestEnd(
      grasps.shape(), std::clamp(report.arc_angle, 0.0, grasps.shape().arc));
  return report;
}

void openJaws(sim::World& world, int arm, const ClosureSettings& settings) {
  world.setJawTarget(arm, settings.open_command);
  world.step(static_cast<int>(std::ceil(settings.open_time / world.timestep())));
}

}  // namespace needlebench::grasp
