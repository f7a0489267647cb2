// The injected perturbation applied in the physics, the park checked against the perturbed
// needle, the tracker, and the physical snap that calibration error causes at a release.
#include <gtest/gtest.h>

#include <cmath>

#include "execution/executor.hpp"
#include "execution/segments.hpp"
#include "motion/handoff.hpp"
#include "motion/scene_validity.hpp"
#include "planning/planner.hpp"
#include "scene_bench.hpp"
#include "sim/grip.hpp"

namespace needlebench::execution {
namespace {

using geometry::Pose;
using geometry::Vec3;

using Bench = SceneBench;

// A handoff of situation `seed`, with `hooks`, from the held start state.
motion::HandoffResult handoff(Bench& b, std::uint64_t seed, const motion::HandoffHooks& hooks,
                              planning::HybridState* target = nullptr) {
  const auto [s, t] = b.handoffSituation(seed);
  b.place(s);
  const auto plan =
      motion::planHandoff(b.setup, t.arm, b.world.armJoints(t.arm), b.world.armJoints(s.arm),
                          s.needle, b.validity.graspTransform(t.grasp), &b.validity.checker());
  EXPECT_TRUE(plan.ok()) << plan.detail;
  if (target) *target = t;
  return motion::runHandoff(b.world, b.setup, plan, t.arm, b.grasps, b.closure, hooks);
}

// The injected rotation is what the jaws admit of the drawn one (pivot about the pad normal and
// roll about the wire), applied exactly; the wire stays between the pads without interpenetration
// beyond 0.1 mm, and the receiving jaws still hold the needle after the giving arm parked.
TEST(PerturbationInjector, AppliesWhatTheJawsAdmitAndKeepsTheWireBetweenThePads) {
  int checked = 0, pivots = 0;
  double worst_penetration = 0.0;
  for (std::uint64_t seed = 1; seed <= 6; ++seed) {
    Bench b;
    util::Rng rng(seed);
    PerturbationInjector injector(uncertainty::PerturbationSpec{true, 0.2, 0.01, 0.5, 0.25, 0.25},
                                  PerturbationMode::kInjected, rng);
    EventLog log;
    planning::HybridState t;
    Pose before, after;
    double penetration = 0.0;
    motion::HandoffHooks hooks;
    hooks.after_release = [&](sim::World& w, const grasp::ClosureReport& closure) {
      w.forward();  // poses of the current state (a step leaves them one integration behind)
      before = w.toolTipPose(t.arm).inverse() * w.needlePose();
      injector.onRelease(w, t.arm, b.grasps, closure.arc_angle, false, log);
      after = w.toolTipPose(t.arm).inverse() * w.needlePose();
      penetration = sim::readGrip(w, t.arm).maxPenetration();
    };
    const auto result = handoff(b, seed, hooks, &t);
    ASSERT_EQ(result.closure.kind, grasp::ClosureKind::kHeld) << result.closure.reason;
    ASSERT_TRUE(result.released);
    ASSERT_EQ(injector.count(), 1);
    const auto& applied = injector.applied().front();
    const double turned = geometry::rotationAngle(before.linear().transpose() * after.linear());
    EXPECT_NEAR(turned, applied.applied, 1e-6) << "seed " << seed;
    EXPECT_LE(applied.applied, applied.drawn + 1e-9);
    // What the jaws admit plus what they cannot hold is the drawn rotation (orthogonal parts).
    if (applied.stopped_by.empty()) {
      EXPECT_NEAR(std::hypot(applied.applied, applied.dropped), applied.drawn, 1e-9);
    }
    EXPECT_LT(penetration, 1e-4) << "seed " << seed;
    worst_penetration = std::max(worst_penetration, penetration);
    const sim::Grip grip = sim::readGrip(b.world, t.arm);
    EXPECT_LT(grip.maxPenetration(), 1e-4);
    EXPECT_TRUE(sim::holdsNeedle(b.world, t.arm, b.closure.min_normal_force)) << "seed " << seed;
    std::printf(
        "seed %llu: drawn %.4f rad (%s), applied %.4f, not held %.4f, penetration %.4f mm\n",
        static_cast<unsigned long long>(seed), applied.drawn,
        uncertainty::toString(injector.drawn().front().axis), applied.applied, applied.dropped,
        1e3 * penetration);
    pivots += applied.applied > 0.1 ? 1 : 0;
    ++checked;
  }
  EXPECT_EQ(checked, 6);
  EXPECT_GE(pivots, 2) << "most drawn rotations have a large admitted part";
  std::printf("worst interpenetration after injection: %.4f mm\n", 1e3 * worst_penetration);
}

// A flat pair of pads cannot hold a wire turned out of their plane: turned by 0.1 rad about the
// axis perpendicular to the wire and the pad normal, it is squeezed back within milliseconds.
TEST(PerturbationInjector, AWireTurnedOutOfThePadPlaneIsSqueezedBack) {
  Bench b;
  const auto [s, t] = b.handoffSituation(3);
  b.place(s);
  b.world.model()->opt.gravity[2] = 0.0;  // nothing but the pads moves the needle
  const Pose tip = b.world.toolTipPose(s.arm);
  const Vec3 normal = tip.linear().col(1);
  const Vec3 centre = sim::readGrip(b.world, s.arm).centre();
  const Pose jaw_T_needle = tip.inverse() * b.world.needlePose();
  // The wire's direction at the grasp, in the pad plane; the out-of-plane axis is across it.
  const Vec3 local = b.world.needlePose().inverse() * centre;
  const double phi = std::atan2(local.y(), local.x());
  Vec3 wire = b.world.needlePose().linear() * Vec3(-std::sin(phi), std::cos(phi), 0.0);
  wire = (wire - wire.dot(normal) * normal).normalized();
  const Vec3 out_of_plane = wire.cross(normal);
  // Open the jaws a little, turn the needle, close again: the pads meet a tilted wire.
  b.world.setJawTarget(s.arm, b.world.jawAngle(s.arm) + 0.05);
  b.world.step(40);
  b.world.setNeedlePose(
      geometry::rotateAboutWorldAxis(b.world.needlePose(), centre, out_of_plane, 0.1));
  b.world.forward();
  b.world.setJawTarget(s.arm, b.closure.close_command);
  b.world.step(100);  // 50 ms
  const Pose now = b.world.toolTipPose(s.arm).inverse() * b.world.needlePose();
  const double left = geometry::rotationAngle(jaw_T_needle.linear().transpose() * now.linear());
  std::printf("turned 0.1 rad out of the pad plane: %.4f rad left after 50 ms\n", left);
  EXPECT_LT(left, 0.02);
}

TEST(PerturbationInjector, NeverAtTheLastHandoffNorWhenDisabledNorInPhysicalMode) {
  Bench b;
  const auto [s, t] = b.handoffSituation(2);
  b.place(s);
  util::Rng rng(1);
  EventLog log;
  const uncertainty::PerturbationSpec on_spec{true, 0.2, 0.01, 0.5, 0.25, 0.25};
  PerturbationInjector on(on_spec, PerturbationMode::kInjected, rng);
  const Pose before = b.world.needlePose();
  on.onRelease(b.world, s.arm, b.grasps, b.grasps[s.grasp].arc_angle, /*last_handoff=*/true, log);
  EXPECT_EQ(on.count(), 0);
  PerturbationInjector off(uncertainty::PerturbationSpec{}, PerturbationMode::kInjected, rng);
  off.onRelease(b.world, s.arm, b.grasps, b.grasps[s.grasp].arc_angle, false, log);
  EXPECT_EQ(off.count(), 0);
  PerturbationInjector physical(on_spec, PerturbationMode::kPhysical, rng);
  EXPECT_FALSE(physical.injects());
  physical.onRelease(b.world, s.arm, b.grasps, b.grasps[s.grasp].arc_angle, false, log);
  EXPECT_EQ(physical.count(), 0);
  EXPECT_LT(geometry::poseError(before, b.world.needlePose()).position, 1e-12);
}

// After a release the giving arm's park is checked against the observed needle: a park through
// the needle is replaced by a clear one from where the arm is, a clear park is kept.
TEST(ParkCheck, AParkThroughTheObservedNeedleIsReplanned) {
  Bench b;
  const auto [s, t] = b.handoffSituation(4);
  b.place(s);
  const int giving = t.arm;  // parked, free: it plays the arm that just let go
  util::Rng rng(1);
  PerturbationInjector injector(uncertainty::PerturbationSpec{}, PerturbationMode::kInjected, rng);
  NoisyTracker tracker(uncertainty::TrackingNoiseSpec{},
                       sim::endoscopeCameraPose(b.scene->spec(), 0), rng);
  EventLog log;
  HoldWatch watch(b.closure, grasp::SlipTolerance{}, b.grasps);
  ExecutionContext ctx{b.wiring(watch, tracker, injector, log), ExecutorParams{}};
  motion::HandoffPlan plan;
  // A park that sweeps the giving arm's jaws through the needle: to the grasp t and back.
  const auto through = b.validity.holdingJoints(t);
  ASSERT_TRUE(through.ok());
  plan.to_park =
      motion::timeJointMove(giving, b.world.armJoints(giving), through.q, b.setup.limits);
  EXPECT_EQ(recheckPark(ctx, giving, plan), ParkCheck::kReplanned);
  EXPECT_LT((plan.to_park.q.back() - b.setup.park[static_cast<std::size_t>(giving)])
                .cwiseAbs()
                .maxCoeff(),
            1e-12);
  EXPECT_EQ(recheckPark(ctx, giving, plan), ParkCheck::kClear);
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

// The needle stores what two grasps disagree about. With exact arms, a release moves the needle
// in the receiving jaws by a few milliradians at most; with the receiving arm's base off by 0.3 deg
// (camera-robot calibration), the closure bends the needle between the jaws and the release lets
// it snap: a perturbation the physics makes by itself.
TEST(PhysicalSnap, CalibrationErrorMakesTheReleaseSnapTheNeedle) {
  double exact_worst = 0.0, off_sum = 0.0;
  int measured = 0, exact_measured = 0;
  for (std::uint64_t seed = 11; seed <= 14; ++seed) {
    for (const double error : {0.0, 0.005}) {
      Bench b;
      const auto [s, t] = b.handoffSituation(seed);
      sim::ArmError e;
      e.base =
          geometry::makePose(Vec3::Zero(), geometry::rotationAboutAxis(Vec3(1.0, 1.0, 0.0), error));
      b.world.setArmError(t.arm, e);
      b.place(s);
      const auto plan =
          motion::planHandoff(b.setup, t.arm, b.world.armJoints(t.arm), b.world.armJoints(s.arm),
                              s.needle, b.validity.graspTransform(t.grasp), &b.validity.checker());
      if (!plan.ok()) continue;
      const auto r = motion::runHandoff(b.world, b.setup, plan, t.arm, b.grasps, b.closure);
      if (r.closure.kind != grasp::ClosureKind::kHeld || !r.released) continue;
      std::printf(
          "seed %llu, base error %.4f rad: snap %.4f rad (Z_p %.2f R_p %.2f T_p %.2f), "
          "%.3f mm\n",
          static_cast<unsigned long long>(seed), error, r.snap.angle, r.snap.normal, r.snap.radial,
          r.snap.tangent, 1e3 * r.snap.displacement);
      if (error == 0.0) {
        exact_worst = std::max(exact_worst, r.snap.angle);
        ++exact_measured;
      } else {
        off_sum += r.snap.angle;
        ++measured;
      }
    }
  }
  // Both sides measured: the bounds on an empty set would pass whatever the physics does.
  ASSERT_GE(measured, 2);
  ASSERT_GE(exact_measured, 2);
  EXPECT_LT(exact_worst, 0.005);
  EXPECT_GT(off_sum / measured, 2.0 * exact_worst);
  EXPECT_GT(off_sum / measured, 0.003);
}

}  // namespace
}  // namespace needlebench::execution
