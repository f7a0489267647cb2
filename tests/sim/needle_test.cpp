// The elastic needle: rest shape, the stiffness of a steel wire measured by bending it, its
// settling after a release, and the true arm under calibration error. Measured quantities with
// tolerances.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <optional>
#include <utility>

#include "robot/psm_kinematics.hpp"
#include "sim/world.hpp"
#include "util/error.hpp"

namespace needlebench::sim {
namespace {

using geometry::Pose;
using geometry::Vec3;

std::shared_ptr<const SceneModel> defaultScene() {
  static const auto scene = std::make_shared<const SceneModel>(SceneSpec{});
  return scene;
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

// Equal and opposite couples on the two end segments bend every joint of the chain by tau/k; the
// end-to-end rotation measures the stiffness per joint against steel's E*I/L (within 5 %), about
// the needle's normal (in-plane bending), its radial axis and its tangent at the ends.
TEST(Needle, BendsWithTheStiffnessOfSteelWire) {
  const NeedleModel& needle = defaultScene()->spec().needle;
  const double k = jointStiffness(needle);
  const double d = 2.0 * needle.shape.wire_radius;
  const double chord =
      2.0 * needle.shape.radius * std::sin(0.5 * needle.shape.arc / needle.shape.segments);
  const double steel = 200e9 * 3.14159265358979323846 * std::pow(d, 4) / 64.0 / chord;
  std::printf("joint stiffness %.3f N*m/rad (steel E*I/L %.3f; G*J/L would be %.3f)\n", k, steel,
              0.8 * steel);
  EXPECT_NEAR(k, steel, 1e-9);
  const int last = needle.shape.segments - 1;
  const int joints = needle.shape.segments - 1;
  const double tau = 0.002;  // N*m
  for (int axis = 0; axis < 3; ++axis) {
    World world(defaultScene());
    world.model()->opt.gravity[2] = 0.0;
    world.setNeedlePose(geometry::makePose(Vec3(0, 0, 0.02), geometry::Mat3::Identity()));
    world.forward();
    const Pose rel0 = world.segmentPose(0).inverse() * world.segmentPose(last);
    // The couple about a fixed world axis; at 0.002 N*m the chain turns by ~18 mrad in all.
    const Vec3 a = Vec3::Unit(axis);
    mjData* data = world.data();
    const int b0 = world.index().segment_body[0];
    const int b1 = world.index().segment_body[static_cast<std::size_t>(last)];
    for (int j = 0; j < 3; ++j) {
      data->xfrc_applied[6 * b0 + 3 + j] = -tau * a(j);
      data->xfrc_applied[6 * b1 + 3 + j] = tau * a(j);
    }
    world.step(static_cast<int>(0.5 / world.timestep()));
    const Pose rel1 = world.segmentPose(0).inverse() * world.segmentPose(last);
    const double turned = geometry::rotationAngle(rel0.linear().transpose() * rel1.linear());
    const double measured = joints * tau / turned;
    std::printf(
        "couple about world axis %d: chain turned %.5f rad, stiffness per joint %.3f "
        "N*m/rad\n",
        axis, turned, measured);
    EXPECT_NEAR(measured / k, 1.0, 0.05);
  }
}

// Bent and let go, the chain returns to its rest shape within 50 ms (the bending modes ring at
// omega = 0.5 / dt and are critically damped): stable at steel's stiffness.
TEST(Needle, SpringsBackFromABendAndSettles) {
  World world(defaultScene());
  world.model()->opt.gravity[2] = 0.0;
  world.setNeedlePose(geometry::makePose(Vec3(0, 0, 0.02), geometry::Mat3::Identity()));
  // Bend the first joint by 0.05 rad.
  const int joint = mj_name2id(world.model(), mjOBJ_JOINT, "needle_bend1");
  ASSERT_GE(joint, 0);
  const int adr = world.model()->jnt_qposadr[joint];
  const Eigen::Quaterniond bend(Eigen::AngleAxisd(0.05, Vec3::UnitZ()));
  world.data()->qpos[adr] = bend.w();
  world.data()->qpos[adr + 1] = bend.x();
  world.data()->qpos[adr + 2] = bend.y();
  world.data()->qpos[adr + 3] = bend.z();
  world.forward();
  const double bent = world.needleShapeError();
  world.step(100);
  const double settled = world.needleShapeError();
  std::printf("bent 0.05 rad at one joint: shape error %.3f mm, after 50 ms %.5f mm\n", 1e3 * bent,
              1e3 * settled);
  EXPECT_GT(bent, 1e-4);
  EXPECT_LT(settled, 0.01 * bent);
}

// The controller sees readings (true joints minus offsets) and the nominal base; the physics moves
// the true arm: its tool tip is where the erroneous base and the offset joints put it.
// Why the needle's speed matters to the integrator. Flung out of the jaws by the contact spring's
// work (issue 29: 650-830 rad/s), a needle in free flight was blown up by the explicit
// gyroscopic (Coriolis) terms of Euler at omega*dt ~ 0.5-1 within tens of steps, MuJoCo's
// bad-qacc reset; the implicit integrator kept that spin bounded. With the contacts overdamped
// (sim::GripPhysics::contact_damping_ratio) a needle leaves the jaws at under ~1 m/s, a few tens
// of rad/s, where Euler is exact enough. The needle spun at `speed` rad/s about an oblique axis
// in free flight for 0.2 s with `integrator`: the kinetic energy's range over it as a fraction
// of the start, or nullopt when the simulation failed (MuJoCo's bad-qacc reset).
std::optional<std::pair<double, double>> freeSpinEnergy(mjtIntegrator integrator, double speed) {
  World world(defaultScene());
  world.model()->opt.gravity[2] = 0.0;
  world.model()->opt.integrator = integrator;
  world.model()->opt.enableflags |= mjENBL_ENERGY;
  world.setNeedlePose(geometry::makePose(Vec3(0, 0, 0.05), geometry::Mat3::Identity()));
  world.forward();
  const Vec3 spin = speed * Vec3(1.0, 2.0, 3.0).normalized();  // rad/s, in the needle frame
  const int dof = world.index().needle_dof;
  for (int j = 0; j < 3; ++j) world.data()->qvel[dof + 3 + j] = spin(j);
  auto energy = [&] {
    world.forward();  // computes the energies (mjENBL_ENERGY)
    return world.data()->energy[0] + world.data()->energy[1];  // bending springs + kinetic
  };
  const double start = energy();
  double lowest = start, highest = start;
  const int steps = static_cast<int>(0.2 / world.timestep());
  try {
    for (int i = 0; i < steps; ++i) {
      world.step();
      const double e = energy();
      lowest = std::min(lowest, e);
      highest = std::max(highest, e);
    }
  } catch (const util::SimulationError& e) {
    std::printf("free spin %.0f rad/s, integrator %d: %s\n", speed, static_cast<int>(integrator),
                e.what());
    return std::nullopt;
  }
  std::printf("free spin %.0f rad/s for 0.2 s, integrator %d: energy %.3g J, %.3f .. %.3f of it\n",
              speed, static_cast<int>(integrator), start, lowest / start, highest / start);
  return std::make_pair(lowest / start, highest / start);
}

// About what a needle leaving the jaws reaches now for a step or two (tests/sim/ejection_test.cpp;
// 64 rad/s at most in the flung trials traced again), for 0.2 s, longer than it flies before it
// lands, with the scene's own integrator: the energy stays within 0.5-1.3 of the start.
TEST(Needle, SpinsFreelyAtFiftyRadPerSecondWithoutBlowingUp) {
  ASSERT_EQ(defaultScene()->model()->opt.integrator, mjINT_EULER);
  const auto range = freeSpinEnergy(mjINT_EULER, 50.0);
  ASSERT_TRUE(range.has_value()) << "simulation error";
  EXPECT_LT(range->second, 1.3);
  EXPECT_GT(range->first, 0.5);
}

// The old cause, measured: the spin of a flung needle, 800 rad/s, blows Euler up and not the
// implicit integrator. Ejections must stay slow for the scene's integrator to be right.
TEST(Needle, EulerBlowsUpTheSpinOfAFlungNeedleAndImplicitDoesNot) {
  const auto euler = freeSpinEnergy(mjINT_EULER, 800.0);
  EXPECT_TRUE(!euler.has_value() || euler->second > 2.0);
  const auto implicit = freeSpinEnergy(mjINT_IMPLICIT, 800.0);
  ASSERT_TRUE(implicit.has_value());
  EXPECT_LT(implicit->second, 1.3);
}

TEST(ArmError, MovesTheTrueArmNotItsReadings) {
  World world(defaultScene());
  const robot::PsmKinematics kin;
  robot::JointVector q;
  q << 0.1, -0.2, 0.12, 0.3, 0.1, -0.1;
  world.setArmJoints(0, q);
  world.forward();
  const Pose nominal_tip = world.scene().spec().rcm[0] * kin.forward(q);
  EXPECT_LT(geometry::poseError(world.toolTipPose(0), nominal_tip).position, 1e-9);
  ArmError e;
  e.base = geometry::makePose(Vec3(0.001, -0.002, 0.0005),
                              geometry::rotationAboutAxis(Vec3(0.3, 1.0, 0.2), 0.01));
  e.joint_offset << 0.01, -0.005, 0.002, 0.02, 0.0, -0.01;
  world.setArmError(0, e);
  // Readings unchanged; the truth moved.
  EXPECT_LT((world.armJoints(0) - q).cwiseAbs().maxCoeff(), 1e-12);
  const Pose true_tip = world.scene().spec().rcm[0] * e.base * kin.forward(q + e.joint_offset);
  EXPECT_LT(geometry::poseError(world.toolTipPose(0), true_tip).position, 1e-9);
  EXPECT_LT(geometry::poseError(world.toolTipPose(0), true_tip).rotation, 1e-9);
  // Servoing to the same target keeps the readings there (the controller closes on readings).
  world.setServoTarget(0, q);
  world.step(400);
  EXPECT_LT((world.armJoints(0) - q).cwiseAbs().maxCoeff(), 2e-4);
  const double moved = (world.toolTipPose(0).translation() - nominal_tip.translation()).norm();
  std::printf("true tool tip %.2f mm from where the nominal kinematics put it\n", 1e3 * moved);
  EXPECT_GT(moved, 1e-3);
  // reset() keeps the error: it belongs to the trial's world, not to its state.
  world.reset();
  world.setArmJoints(0, q);
  world.forward();
  EXPECT_LT(geometry::poseError(world.toolTipPose(0), true_tip).position, 1e-9);
}

}  // namespace
}  // namespace needlebench::sim
