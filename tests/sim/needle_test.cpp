// The elastic needle: rest shape, bending under a clamp mismatch, spring-back, and the grasp
// lock's hold. Measured quantities with tolerances.
#include <gtest/gtest.h>

#include <cmath>

#include "grasp/grasp_set.hpp"
#include "robot/psm_kinematics.hpp"
#include "sim/grasp_lock.hpp"
#include "sim/world.hpp"

namespace needlebench::sim {
namespace {

using geometry::Pose;
using geometry::Vec3;

std::shared_ptr<const SceneModel> defaultScene() {
  static const auto scene = std::make_shared<const SceneModel>(SceneSpec{});
  return scene;
}

// Places the first `arms` arms' tips at grasps of the needle (held at the workspace centre, plane
// horizontal) with IK solutions, the two grasp points at least 90 degrees apart.
struct TwoArmHold {
  int segment[2] = {-1, -1};
};

TwoArmHold holdWithArms(World& world, int arms) {
  const auto& spec = world.scene().spec();
  const grasp::GraspSet grasps(grasp::GraspSetSpec::paperDefault(), spec.needle.shape,
                               spec.jaw.length);
  const robot::PsmKinematics kin;
  const Pose needle = geometry::makePose(spec.workspace_centre, geometry::Mat3::Identity());
  world.setNeedlePose(needle);
  TwoArmHold hold;
  double used_angle = -10.0;
  for (int arm = 0; arm < arms; ++arm) {
    for (const auto& g : grasps.all()) {
      if (std::abs(g.arc_angle - used_angle) < 1.5) continue;
      // Prefer grasps near the arm's own side of the needle.
      const Pose tip = needle * grasps.needleToTip(g);
      const auto ik = kin.inverse(world.rcmPose(arm).inverse() * tip, robot::JointVector::Zero());
      if (!ik.ok() || ik.q(2) < 0.05) continue;
      world.setArmJoints(arm, ik.q);
      world.setJawAngle(arm, 0.15);
      world.forward();
      const double step = spec.needle.shape.arc / spec.needle.shape.segments;
      hold.segment[arm] =
          std::min(spec.needle.shape.segments - 1, static_cast<int>(g.arc_angle / step));
      used_angle = g.arc_angle;
      break;
    }
  }
  return hold;
}

TEST(Needle, RestShapeDoesNotDriftInTenSeconds) {
  World world(defaultScene());
  world.model()->opt.gravity[2] = 0.0;  // free-floating: only the bending springs act
  world.setNeedlePose(geometry::makePose(Vec3(0, 0, 0.02), geometry::Mat3::Identity()));
  world.forward();
  world.step(static_cast<int>(10.0 / world.timestep()));
  std::printf("rest shape error after 10 s: %.2e m\n", world.needleShapeError());
  EXPECT_LT(world.needleShapeError(), 1e-6);
}

TEST(Needle, HeldByBothArmsWithMismatchBendsThenSpringsBack) {
  World world(defaultScene());
  const TwoArmHold hold = holdWithArms(world, 2);
  ASSERT_GE(hold.segment[0], 0);
  ASSERT_GE(hold.segment[1], 0);
  lockGrasp(world, 0, hold.segment[0]);
  lockGrasp(world, 1, hold.segment[1]);
  world.step(1000);
  const double held_error = world.needleShapeError();
  EXPECT_LT(held_error, 2e-4) << "consistent holds should keep the rest shape (gravity sag only)";

  // Roll the second arm's wrist by 0.05 rad: the two clamps now disagree and the needle bends.
  robot::JointVector q = world.servoTarget(1);
  q(3) += 0.05;
  world.setServoTarget(1, q);
  world.step(2000);
  const double bent_error = world.needleShapeError();
  EXPECT_GT(bent_error, held_error + 2e-4) << "a 0.05 rad mismatch must bend the needle";

  // Let go with the second arm: the needle springs back toward its rest shape.
  releaseGrasp(world, 1);
  world.setJawTarget(1, 0.6);
  world.step(1000);
  const double released_error = world.needleShapeError();
  EXPECT_LT(released_error, 0.25 * bent_error);
  std::printf("shape error: held %.3f mm, bent %.3f mm, released %.3f mm\n", 1e3 * held_error,
              1e3 * bent_error, 1e3 * released_error);
}

TEST(GraspLock, HoldsTheNeedleAtTheRelativePoseItLockedAt) {
  World world(defaultScene());
  const TwoArmHold hold = holdWithArms(world, 1);  // the other arm stays retracted
  ASSERT_GE(hold.segment[0], 0);
  lockGrasp(world, 0, hold.segment[0]);
  ASSERT_EQ(lockedSegment(world, 0), hold.segment[0]);
  const Pose rel0 = world.yawLinkPose(0).inverse() * world.segmentPose(hold.segment[0]);
  // Swing the holding arm's wrist and yaw.
  robot::JointVector q = world.servoTarget(0);
  for (int k = 0; k < 2000; ++k) {
    q(0) += 2e-5;
    q(3) += 2e-4;
    world.setServoTarget(0, q);
    world.step();
  }
  const Pose rel1 = world.yawLinkPose(0).inverse() * world.segmentPose(hold.segment[0]);
  const auto err = geometry::poseError(rel0, rel1);
  EXPECT_LT(err.position, 1e-4);
  EXPECT_LT(err.rotation, 0.01);
  releaseGrasp(world, 0);
  EXPECT_FALSE(lockedSegment(world, 0).has_value());
}

}  // namespace
}  // namespace needlebench::sim
