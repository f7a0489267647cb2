#include "grasp/hold.hpp"

#include <cmath>

#include "sim/grip.hpp"

namespace needlebench::grasp {

GraspReference captureGrasp(const sim::World& world, int arm, double nominal_depth_from_tip,
                            double jaw_length) {
  GraspReference ref;
  ref.arm = arm;
  const geometry::Pose tip = world.toolTipPose(arm);
  const geometry::Pose needle = world.needlePose();
  ref.tip_T_needle = tip.inverse() * needle;
  const sim::Grip grip = sim::readGrip(world, arm);
  const bool touching = grip.bladeForce(0) > 0.0 || grip.bladeForce(1) > 0.0;
  const geometry::Vec3 world_point =
      touching ? grip.centre()
               : geometry::Vec3(tip * geometry::Vec3(0, 0, jaw_length - nominal_depth_from_tip));
  ref.grasp_point = needle.inverse() * world_point;
  return ref;
}

Slip slipBetween(const GraspReference& ref, const geometry::Pose& tip_T_needle_now) {
  Slip s;
  s.position = (tip_T_needle_now * ref.grasp_point - ref.tip_T_needle * ref.grasp_point).norm();
  s.rotation =
      geometry::rotationAngle(ref.tip_T_needle.linear().transpose() * tip_T_needle_now.linear());
  return s;
}

Slip measureSlip(const sim::World& world, const GraspReference& ref) {
  return slipBetween(ref, world.toolTipPose(ref.arm).inverse() * world.needlePose());
}

const char* toString(HoldVerdict v) {
  switch (v) {
    case HoldVerdict::kHolding:
      return "holding";
    case HoldVerdict::kSlipped:
      return "slipped";
    case HoldVerdict::kDropped:
      return "dropped";
  }
  return "holding";
}

HoldVerdict judgeHold(const Slip& slip, double time_without_holder,
                      const SlipTolerance& tolerance) {
  if (time_without_holder >= tolerance.drop_time) return HoldVerdict::kDropped;
  if (slip.position > tolerance.position || slip.rotation > tolerance.rotation) {
    return HoldVerdict::kSlipped;
  }
  return HoldVerdict::kHolding;
}

AxisSplit splitRelativeMotion(const geometry::Pose& before, const geometry::Pose& after,
                              const geometry::NeedleShape& shape, double phi) {
  AxisSplit split;
  // The needle's own motion, in the needle frame (before): needle_before_T_needle_after.
  const geometry::Pose motion = before.inverse() * after;
  const Eigen::AngleAxisd aa(motion.linear());
  const geometry::Pose frame = geometry::arcFrame(shape, phi);  // x T_p, y -R_p, z Z_p
  // Below this the axis is numerical noise: report no rotation.
  constexpr double kNoRotation = 1e-12;
  split.angle = std::abs(aa.angle()) < kNoRotation ? 0.0 : std::abs(aa.angle());
  const geometry::Vec3 p = frame.translation();
  split.displacement = (motion * p - p).norm();
  if (split.angle > 0.0) {
    const geometry::Vec3 axis = frame.linear().transpose() * aa.axis();
    split.tangent = axis.x() * axis.x();
    split.radial = axis.y() * axis.y();
    split.normal = axis.z() * axis.z();
  }
  return split;
}

}  // namespace needlebench::grasp
