#include "grasp/closure.hpp"

#include <algorithm>
#include <cmath>
#include <map>

#include "sim/grasp_lock.hpp"

namespace needlebench::grasp {

const char* toString(ClosureKind kind) {
  switch (kind) {
    case ClosureKind::kSecure:
      return "secure";
    case ClosureKind::kInsecure:
      return "insecure";
    case ClosureKind::kMissed:
      return "missed";
  }
  return "missed";
}

ClosureReport closeJaws(sim::World& world, int arm, const GraspSet& grasps,
                        const ClosureThresholds& t) {
  world.setJawTarget(arm, t.close_command);
  world.step(static_cast<int>(std::ceil(t.close_time / world.timestep())));

  ClosureReport report;
  const auto contacts = sim::jawNeedleContacts(world, arm);
  std::array<double, 2> pad_force{0.0, 0.0};
  std::map<int, double> force_by_segment;
  geometry::Vec3 centre = geometry::Vec3::Zero();
  double weight = 0.0;
  for (std::size_t pad = 0; pad < 2; ++pad) {
    for (const auto& c : contacts[pad]) {
      pad_force[pad] += c.normal_force;
      force_by_segment[c.segment] += c.normal_force;
      centre += c.normal_force * c.position;
      weight += c.normal_force;
    }
  }
  report.squeeze = std::min(pad_force[0], pad_force[1]);
  if (report.squeeze < t.min_normal_force) {
    report.kind = ClosureKind::kMissed;
    report.reason = "no wire between both pads (squeeze " + std::to_string(report.squeeze) + " N)";
    return report;
  }
  centre /= weight;
  report.segment =
      std::max_element(force_by_segment.begin(), force_by_segment.end(),
                       [](const auto& a, const auto& b) { return a.second < b.second; })
          ->first;
  const geometry::Vec3 in_tip = world.toolTipPose(arm).inverse() * centre;
  report.depth_from_jaw_tip = grasps.jawLength() - in_tip.z();
  const geometry::Vec3 in_needle = world.needlePose().inverse() * centre;
  report.arc_angle = std::atan2(in_needle.y(), in_needle.x());
  if (report.arc_angle < -0.5 * (6.283185307179586 - grasps.shape().arc)) {
    report.arc_angle += 6.283185307179586;
  }
  report.distance_to_end = geometry::distanceToNearestEnd(
      grasps.shape(), std::clamp(report.arc_angle, 0.0, grasps.shape().arc));
  if (report.depth_from_jaw_tip < t.min_depth_from_jaw_tip) {
    report.kind = ClosureKind::kInsecure;
    report.reason =
        "wire " + std::to_string(report.depth_from_jaw_tip * 1e3) + " mm from the jaw tip";
  } else if (report.distance_to_end < t.min_distance_to_needle_end) {
    report.kind = ClosureKind::kInsecure;
    report.reason =
        "grasp point " + std::to_string(report.distance_to_end * 1e3) + " mm from a needle end";
  } else {
    report.kind = ClosureKind::kSecure;
    sim::lockGrasp(world, arm, report.segment);
  }
  return report;
}

void openJaws(sim::World& world, int arm, const ClosureThresholds& t) {
  sim::releaseGrasp(world, arm);
  world.setJawTarget(arm, t.open_command);
  world.step(static_cast<int>(std::ceil(t.open_time / world.timestep())));
}

}  // namespace needlebench::grasp
