// The joint servo follows Cartesian tool-tip lines through the physics (actuators, gravity
// compensated), and the jaws open and close through their own actuators.
#include <gtest/gtest.h>

#include <cmath>

#include "robot/psm_kinematics.hpp"
#include "sim/world.hpp"

namespace needlebench::sim {
namespace {

using geometry::Pose;
using geometry::Vec3;

std::shared_ptr<const SceneModel> defaultScene() {
  static const auto scene = std::make_shared<const SceneModel>(SceneSpec{});
  return scene;
}

// A tip pose over the workspace with the wrist straight, as the arm naturally points.
Pose naturalTipPose(const World& world, int arm, const Vec3& world_point) {
  const robot::PsmKinematics kin;
  const Pose base = world.rcmPose(arm);
  const Vec3 p = base.inverse() * world_point;
  robot::JointVector q = robot::JointVector::Zero();
  q(0) = std::atan2(p.x(), -p.z());
  q(1) = -std::atan2(p.y(), std::hypot(p.x(), p.z()));
  q(2) = p.norm() + 0.0156 - 0.0091;  // tip (not wrist) at the point
  return base * kin.forward(q);
}

struct Tracking {
  double max_during_motion = 0.0;
  double steady = 0.0;
};

// Moves arm's tip along a straight line at `speed`, then holds; tip error vs the commanded pose.
Tracking followLine(World& world, int arm, const Vec3& delta, double speed) {
  const robot::PsmKinematics kin;
  const Pose base = world.rcmPose(arm);
  const Pose start = naturalTipPose(world, arm, world.scene().spec().workspace_centre);
  auto ik = kin.inverse(base.inverse() * start, robot::JointVector::Zero());
  EXPECT_TRUE(ik.ok()) << robot::toString(ik.status);
  world.setArmJoints(arm, ik.q);
  world.forward();
  world.step(400);  // settle
  const double duration = delta.norm() / speed;
  const double dt = world.timestep();
  const int steps = static_cast<int>(std::ceil(duration / dt));
  Tracking result;
  robot::JointVector q_prev = ik.q;
  for (int k = 1; k <= steps + 2000; ++k) {
    const double s = std::min(1.0, k * dt / duration);
    Pose target = start;
    target.translation() += s * delta;
    const auto sol = kin.inverse(base.inverse() * target, q_prev);
    EXPECT_TRUE(sol.ok());
    const robot::JointVector qdot =
        k <= steps ? ((sol.q - q_prev) / dt).eval() : robot::JointVector::Zero().eval();
    world.setServoTarget(arm, sol.q, qdot);
    q_prev = sol.q;
    world.step();
    const double err = (world.toolTipPose(arm).translation() - target.translation()).norm();
    if (k <= steps) result.max_during_motion = std::max(result.max_during_motion, err);
    result.steady = err;
  }
  return result;
}

// The free needle lies flat on the table, out of the way of the arms.
void parkNeedle(World& world) {
  const auto& spec = world.scene().spec();
  world.setNeedlePose(
      geometry::makePose(Vec3(0.1, 0.1, spec.table_height + spec.needle.shape.wire_radius),
                         geometry::Mat3::Identity()));
  world.forward();
}

TEST(Servo, FollowsCartesianLineAtOneCentimetrePerSecond) {
  for (int arm = 0; arm < kArms; ++arm) {
    // A fresh world: the other arm stays retracted (q = 0) at its RCM, out of the way.
    World world(defaultScene());
    parkNeedle(world);
    const Tracking t = followLine(world, arm, Vec3(0.01, 0.02, -0.01), 0.01);
    std::printf("arm %d: max error during motion %.4f mm, steady %.4f mm\n", arm + 1,
                1e3 * t.max_during_motion, 1e3 * t.steady);
    EXPECT_LT(t.max_during_motion, 0.5e-3);
    EXPECT_LT(t.steady, 0.2e-3);
  }
}

TEST(Servo, JawsOpenAndCloseThroughActuators) {
  World world(defaultScene());
  world.setJawTarget(0, 0.8);
  world.step(600);
  EXPECT_NEAR(world.jawAngle(0), 0.8, 0.02);
  world.setJawTarget(0, 0.0);
  world.step(600);
  EXPECT_NEAR(world.jawAngle(0), 0.0, 0.02);
}

}  // namespace
}  // namespace needlebench::sim
