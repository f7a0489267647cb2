#include "render/presentation.hpp"

#include <cmath>

#include "geometry/needle_arc.hpp"

namespace needlebench::render {
namespace {

using geometry::Mat3;
using geometry::Pose;
using geometry::Vec3;

constexpr double kPi = 3.14159265358979323846;

// Where each arm meets the needle: PSM1 (on the -x side) near the tip end, PSM2 near the base.
constexpr double kGraspArcAngle[sim::kArms] = {5.0 * kPi / 6.0, kPi / 6.0};
// Wire 4 mm from the 9.5 mm jaw tip (the paper's nominal grasp depth), i.e. 5.5 mm from the pivot.
constexpr double kPivotToWire = 0.0055;
// PSM2 waits this far back along its jaws, so both the gap and the open jaws show.
constexpr double kApproachBackoff[sim::kArms] = {0.0, 0.006};
// Roll of the jaws about the needle tangent, away from the shaft direction. The blades open
// normal to the wire and the jaw axis; for PSM2 this turns the opening toward the image plane so
// the open jaws read as two blades (at roll 0 they overlap in the endoscope's view).
constexpr double kJawRoll[sim::kArms] = {0.0, 1.0};
// Closed on the 0.8 mm wire at 5.5 mm: 2 asin(0.4 / 5.5) ~ 0.15 rad; open as the paper's planner.
constexpr double kJaw[sim::kArms] = {0.15, 0.523};

// Fallback joints (from the IK below for the default scene and needle), used when IK fails.
robot::JointVector fallbackJoints(int arm) {
  robot::JointVector q;
  if (arm == 0) {
    q << -0.074741, 0.011162, 0.139639, -2.427878, 0.140532, 0.0;
  } else {
    q << -0.130368, 0.035959, 0.139286, 2.438900, -0.140937, -1.073622;
  }
  return q;
}

}  // namespace

Pose defaultNeedlePose(const sim::SceneSpec& spec) {
  const Mat3 tilt = Eigen::AngleAxisd(kPi / 6.0, Vec3::UnitX()).toRotationMatrix();
  // The arc spans y in [0, r] of the needle frame: shift it so its middle sits on the centre.
  const Vec3 origin = spec.workspace_centre - tilt * Vec3(0.0, 0.5 * spec.needle.shape.radius, 0.0);
  return geometry::makePose(origin, tilt);
}

PresentationPose presentationPose(const sim::World& world, const Pose& needle) {
  PresentationPose pose;
  pose.needle = needle;
  const geometry::NeedleShape& shape = world.scene().spec().needle.shape;
  const robot::PsmKinematics kinematics;
  for (int arm = 0; arm < sim::kArms; ++arm) {
    const auto a = static_cast<std::size_t>(arm);
    pose.jaw[a] = kJaw[a];
    pose.q[a] = fallbackJoints(arm);
    pose.from_ik[a] = false;
    const Pose rcm = world.rcmPose(arm);
    const Pose at = needle * geometry::arcFrame(shape, kGraspArcAngle[a]);
    const Vec3 grasp = at.translation();
    const Vec3 tangent = at.linear().col(0);
    // Jaws along the shaft as far as the wire allows: perpendicular to the tangent, so the wire
    // lies across them along the yaw axis x7.
    const Vec3 shaft = (grasp - rcm.translation()).normalized();
    const Vec3 z7_shaft = (shaft - shaft.dot(tangent) * tangent).normalized();
    // Preferred roll first, then the plain one; either sign of x7 along the wire is a grasp.
    // Take the first candidate whose IK is within limits.
    for (const double roll : {kJawRoll[a], 0.0}) {
      const Vec3 z7 = geometry::rotationAboutAxis(tangent, roll) * z7_shaft;
      for (const double sign : {1.0, -1.0}) {
        const Vec3 x7 = sign * tangent;
        Mat3 r;
        r.col(0) = x7;
        r.col(1) = z7.cross(x7);
        r.col(2) = z7;
        const Vec3 pivot = grasp - (kPivotToWire + kApproachBackoff[a]) * z7;
        const Pose base_T_tip = rcm.inverse() * geometry::makePose(pivot, r);
        const robot::IkResult ik = kinematics.inverse(base_T_tip, robot::JointVector::Zero());
        if (ik.ok()) {
          pose.q[a] = ik.q;
          pose.from_ik[a] = true;
          break;
        }
      }
      if (pose.from_ik[a]) break;
    }
  }
  return pose;
}

void applyPresentationPose(sim::World& world, const PresentationPose& pose) {
  world.straightenNeedle();
  world.setNeedlePose(pose.needle);
  for (int arm = 0; arm < sim::kArms; ++arm) {
    const auto a = static_cast<std::size_t>(arm);
    world.setArmJoints(arm, pose.q[a]);
    world.setJawAngle(arm, pose.jaw[a]);
  }
  world.forward();
}

}  // namespace needlebench::render
