// The perturbation injector applied in the physics, the tracker, and the natural snap of the
// elastic needle when one of two inconsistent grasps lets go.
#include <gtest/gtest.h>

#include <cmath>

#include "execution/executor.hpp"
#include "motion/handoff.hpp"
#include "motion/scene_validity.hpp"
#include "planning/planner.hpp"
#include "scene_bench.hpp"
#include "sim/grasp_lock.hpp"

namespace needlebench::execution {
namespace {

using geometry::Pose;
using geometry::Vec3;

using Bench = SceneBench;

TEST(PerturbationInjector, NeedleTurnsRelativeToTheReceivingJawByTheDrawnRotation) {
  int checked = 0;
  for (std::uint64_t seed = 1; seed <= 6; ++seed) {
    Bench b;
    const auto [s, t] = b.handoffSituation(seed);
    b.place(s);
    const auto plan =
        motion::planHandoff(b.setup, t.arm, b.world.armJoints(t.arm), b.world.armJoints(s.arm),
                            s.needle, b.validity.graspTransform(t.grasp), &b.validity.checker());
    ASSERT_TRUE(plan.ok());
    util::Rng rng(seed);
    PerturbationInjector injector(uncertainty::PerturbationSpec{true, 0.2, 0.01, 0.5, 0.25, 0.25},
                                  rng);
    EventLog log;
    Pose rel_before;
    const auto result =
        motion::runHandoff(b.world, b.setup, plan, t.arm, b.grasps, b.thresholds,
                           [&](sim::World& w, const grasp::ClosureReport& closure) {
                             rel_before = w.yawLinkPose(t.arm).inverse() * w.needlePose();
                             injector.onRelease(w, t.arm, b.grasps, closure.arc_angle, false, log);
                           });
    ASSERT_EQ(result.closure.kind, grasp::ClosureKind::kSecure);
    ASSERT_EQ(injector.count(), 1);
    const auto& p = injector.applied().front();
    // After the giving arm retreated and parked, the lock kept the perturbed relative pose.
    const Pose rel_end = b.world.yawLinkPose(t.arm).inverse() * b.world.needlePose();
    const Eigen::Matrix3d yaw_R = b.world.yawLinkPose(t.arm).linear();
    // The relative rotation the drawn perturbation means, in the jaw frame.
    const Eigen::Matrix3d drawn =
        Eigen::AngleAxisd(p.angle, yaw_R.transpose() * p.world_axis).toRotationMatrix();
    const double err =
        geometry::rotationAngle((drawn * rel_before.linear()).transpose() * rel_end.linear());
    EXPECT_LT(err, 1e-3) << "seed " << seed << " axis " << uncertainty::toString(p.axis);
    std::printf("perturbation %s %.4f rad: relative rotation error %.2e rad\n",
                uncertainty::toString(p.axis), p.angle, err);
    EXPECT_NEAR(geometry::rotationAngle(rel_before.linear().transpose() * rel_end.linear()),
                std::abs(p.angle), 1e-3);
    ++checked;
  }
  EXPECT_EQ(checked, 6);
}

TEST(PerturbationInjector, NeverAtTheLastHandoffOrWhenDisabled) {
  Bench b;
  const auto [s, t] = b.handoffSituation(2);
  b.place(s);
  util::Rng rng(1);
  EventLog log;
  PerturbationInjector on(uncertainty::PerturbationSpec{true, 0.2, 0.01, 0.5, 0.25, 0.25}, rng);
  const Pose before = b.world.needlePose();
  on.onRelease(b.world, s.arm, b.grasps, b.grasps[s.grasp].arc_angle, /*last_handoff=*/true, log);
  EXPECT_EQ(on.count(), 0);
  PerturbationInjector off(uncertainty::PerturbationSpec{}, rng);
  off.onRelease(b.world, s.arm, b.grasps, b.grasps[s.grasp].arc_angle, false, log);
  EXPECT_EQ(off.count(), 0);
  EXPECT_LT(geometry::poseError(before, b.world.needlePose()).position, 1e-12);
}

TEST(NoisyTracker, NoiselessReportsTheTruthAndDepthNoiseIsAlongTheCameraAxis) {
  Bench b;
  const auto [s, t] = b.handoffSituation(2);
  b.place(s);
  const Pose camera = sim::endoscopeCameraPose(b.scene->spec(), 0);
  util::Rng rng(99);
  NoisyTracker exact(uncertainty::TrackingNoiseSpec{}, camera, rng);
  EXPECT_EQ(exact.observe(b.world).matrix(), b.world.needlePose().matrix());
  NoisyTracker noisy(uncertainty::TrackingNoiseSpec{0.0, 0.002, 0.0}, camera, rng);
  const Vec3 depth_axis = -camera.linear().col(2);
  double sum2 = 0.0, lateral2 = 0.0;
  const int n = 10000;
  for (int i = 0; i < n; ++i) {
    const Vec3 d = noisy.observe(b.world).translation() - b.world.needlePose().translation();
    sum2 += std::pow(d.dot(depth_axis), 2);
    lateral2 += (d - d.dot(depth_axis) * depth_axis).squaredNorm();
  }
  // Sample sd within 4 sigma of its sampling distribution (sd of s/sigma ~ 1/sqrt(2n)).
  EXPECT_NEAR(std::sqrt(sum2 / n) / 0.002, 1.0, 4.0 / std::sqrt(2.0 * n));
  EXPECT_LT(lateral2, 1e-20);
}

// The physical side of the elastic needle: the receiving grasp closes 0.5 mm and 0.05 rad away
// from the nominal one, so the two jaws hold the needle inconsistently; when the giving jaw opens
// the needle springs. Prints the size of that natural snap (for the issue note).
TEST(NaturalSnap, InconsistentGraspsSpringTheNeedleWhenOneOpens) {
  double worst_rotation = 0.0, worst_position = 0.0;
  int measured = 0;
  for (std::uint64_t seed = 1; seed <= 5; ++seed) {
    Bench b;
    const auto [s, t] = b.handoffSituation(seed + 10);
    b.place(s);
    const Pose off = b.validity.graspTransform(t.grasp) *
                     geometry::makePose(Vec3(0.0005, 0.0, 0.0),
                                        geometry::rotationAboutAxis(Vec3::UnitY(), 0.05));
    const auto plan = motion::planHandoff(b.setup, t.arm, b.world.armJoints(t.arm),
                                          b.world.armJoints(s.arm), s.needle, off, nullptr);
    if (!plan.ok()) continue;
    // The handoff's steps by hand, to look at the needle just before and after the release.
    b.world.setJawTarget(t.arm, b.thresholds.open_command);
    motion::execute(b.world, plan.to_pregrasp, b.setup.limits);
    motion::execute(b.world, plan.approach, b.setup.limits);
    const auto closure = grasp::closeJaws(b.world, t.arm, b.grasps, b.thresholds);
    if (closure.kind != grasp::ClosureKind::kSecure) continue;
    const Pose before_release = b.world.yawLinkPose(t.arm).inverse() * b.world.needlePose();
    grasp::openJaws(b.world, s.arm, b.thresholds);
    b.world.step(200);
    const Pose after_release = b.world.yawLinkPose(t.arm).inverse() * b.world.needlePose();
    const auto snap = geometry::poseError(before_release, after_release);
    std::printf("natural snap (seed %llu): %.3f mm, %.4f rad\n",
                static_cast<unsigned long long>(seed), 1e3 * snap.position, snap.rotation);
    worst_rotation = std::max(worst_rotation, snap.rotation);
    worst_position = std::max(worst_position, snap.position);
    ++measured;
  }
  ASSERT_GT(measured, 0);
  std::printf("natural snap, worst of %d: %.3f mm, %.4f rad\n", measured, 1e3 * worst_position,
              worst_rotation);
  EXPECT_TRUE(std::isfinite(worst_rotation));
  EXPECT_LT(worst_rotation, 0.2) << "a 0.05 rad grasp error should not snap more than 0.2 rad";
}

}  // namespace
}  // namespace needlebench::execution
