// The injected perturbation applied in the physics in both holds, the park checked against the
// perturbed needle, and the physical snap that calibration error causes at a release.
#include <gtest/gtest.h>

#include <cmath>
#include <set>

#include "execution/executor.hpp"
#include "execution/segments.hpp"
#include "motion/handoff.hpp"
#include "motion/scene_validity.hpp"
#include "motion/trajectory.hpp"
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

uncertainty::PerturbationSpec paperSpec(uncertainty::PerturbationHold hold,
                                        double magnitude = 0.2) {
  return uncertainty::PerturbationSpec{true, magnitude, 0.01, 0.5, 0.25, 0.25, hold};
}

// The needle in the receiving arm's jaws (tip_T_needle), from the current state's poses.
Pose inJaws(sim::World& w, int arm) {
  w.forward();  // poses of the current state (a step leaves them one integration behind)
  return w.toolTipPose(arm).inverse() * w.needlePose();
}

double rotationBetween(const Pose& a, const Pose& b) {
  return geometry::rotationAngle(a.linear().transpose() * b.linear());
}

// In both holds the full drawn angle is applied outside obstacle stops, and the jaws keep it:
// measured as the needle's rotation in the receiving jaws from just before the injection to
// 100 ms after it, over several handoffs (grasps of different rolls). With contact the axis is
// one the pads hold (at most 30 deg out of their plane), the wire stays between the pads
// without interpenetration beyond 0.2 mm (a squeezed wire sits ~0.1 mm into the overdamped pads,
// sim::GripPhysics::contact_damping_ratio) and the jaws still hold it after the giving arm parked.
TEST(PerturbationInjector, BothHoldsApplyTheFullDrawnAngleAndKeepIt) {
  for (const auto hold :
       {uncertainty::PerturbationHold::kContact, uncertainty::PerturbationHold::kAttach}) {
    int free = 0;
    double worst = 0.0;
    std::set<long> rolls;
    for (std::uint64_t seed = 1; seed <= 6; ++seed) {
      Bench b;
      util::Rng rng(seed);
      referee::PerturbationInjector injector(paperSpec(hold), referee::PerturbationMode::kInjected,
                                             rng);
      referee::EventLog log;
      planning::HybridState t;
      double turned = 0.0, penetration = 0.0;
      motion::HandoffHooks hooks;
      hooks.after_release = [&](sim::World& w, const grasp::ClosureReport& closure) {
        const Pose before = inJaws(w, t.arm);
        injector.inject(w, t.arm, b.grasps, closure.arc_angle, log);
        w.step(100);
        turned = rotationBetween(before, inJaws(w, t.arm));
        penetration = sim::readGrip(w, t.arm).maxPenetration();
      };
      const auto result = handoff(b, seed, hooks, &t);
      ASSERT_EQ(result.closure.kind, grasp::ClosureKind::kHeld) << result.closure.reason;
      ASSERT_TRUE(result.released);
      ASSERT_EQ(injector.count(), 1);
      const auto& applied = injector.applied().front();
      const auto& drawn = injector.drawn().front();
      rolls.insert(std::lround(b.grasps[t.grasp].roll * 180.0 / 3.14159265358979323846));
      std::printf(
          "%s, seed %llu, roll %.0f deg: drawn %.4f rad (%s), applied %.4f, kept %.4f%s%s\n",
          uncertainty::toString(hold), static_cast<unsigned long long>(seed),
          b.grasps[t.grasp].roll * 180.0 / 3.14159265358979323846, applied.drawn,
          uncertainty::toString(drawn.axis), applied.applied, turned,
          applied.stopped_by.empty() ? "" : ", stopped by ", applied.stopped_by.c_str());
      EXPECT_NEAR(applied.drawn, 0.2, 0.01 + 1e-12);
      EXPECT_LE(applied.applied, applied.drawn + 1e-12);
      if (applied.stopped_by.empty()) {
        ++free;
        EXPECT_EQ(applied.applied, applied.drawn) << "seed " << seed;
        // The pose the jaws keep: the drawn angle, within what 100 ms of holding moves it.
        EXPECT_NEAR(turned, applied.drawn, 0.01) << "seed " << seed;
        worst = std::max(worst, std::abs(turned - applied.drawn));
      }
      if (hold == uncertainty::PerturbationHold::kContact) {
        EXPECT_LE(applied.axis_tilt, uncertainty::kMaxHeldTilt + 1e-12);
        EXPECT_LT(penetration, 2e-4) << "seed " << seed;
        EXPECT_EQ(b.world.attachedArm(), -1);
        EXPECT_TRUE(sim::holdsNeedle(b.world, t.arm, b.closure.min_normal_force))
            << "seed " << seed;
      } else {
        EXPECT_EQ(applied.axis_tilt, 0.0);
        EXPECT_EQ(b.world.attachedArm(), t.arm);
        EXPECT_FALSE(b.world.insertContactsOn(t.arm));
        EXPECT_EQ(sim::readGrip(b.world, t.arm).squeeze(), 0.0);  // the pads are off
      }
    }
    EXPECT_GE(free, 4) << uncertainty::toString(hold);
    EXPECT_GE(rolls.size(), 2u) << "the seeds cover grasps of more than one roll";
    std::printf("%s: %d of 6 free, worst |kept - drawn| %.5f rad\n", uncertainty::toString(hold),
                free, worst);
  }
}

// Hold attach: the needle stays at the perturbed pose in the receiving jaws through a transfer
// (the receiving arm moves, the giving arm parked), until those jaws open: then it is released
// and the jaws' contacts come back once they are open.
TEST(PerturbationInjector, AttachKeepsThePerturbedPoseThroughATransferUntilTheJawOpens) {
  int checked = 0;
  for (std::uint64_t seed = 1; seed <= 4; ++seed) {
    Bench b;
    util::Rng rng(seed);
    referee::PerturbationInjector injector(paperSpec(uncertainty::PerturbationHold::kAttach),
                                           referee::PerturbationMode::kInjected, rng);
    referee::EventLog log;
    planning::HybridState t;
    Pose perturbed;
    double turned = 0.0;
    motion::HandoffHooks hooks;
    hooks.after_release = [&](sim::World& w, const grasp::ClosureReport& closure) {
      const Pose before = inJaws(w, t.arm);
      injector.inject(w, t.arm, b.grasps, closure.arc_angle, log);
      perturbed = inJaws(w, t.arm);
      turned = rotationBetween(before, perturbed);
    };
    const auto result = handoff(b, seed, hooks, &t);
    ASSERT_TRUE(result.released);
    const auto& applied = injector.applied().front();
    if (!applied.stopped_by.empty()) continue;
    EXPECT_NEAR(turned, applied.drawn, 1e-6);
    ASSERT_EQ(b.world.attachedArm(), t.arm);
    // The transfer: every joint of the receiving arm moves, over about half a second.
    const robot::JointVector q0 = b.world.armJoints(t.arm);
    robot::JointVector q1 = q0;
    q1(0) += 0.08;
    q1(1) -= 0.06;
    q1(2) += 0.01;
    q1(3) += 0.4;
    q1(4) += 0.3;
    q1(5) -= 0.3;
    double worst_rotation = 0.0, worst_position = 0.0;
    auto drift = [&](const sim::World& w) {
      const Pose now = w.toolTipPose(t.arm).inverse() * w.needlePose();
      worst_rotation = std::max(worst_rotation, rotationBetween(perturbed, now));
      worst_position =
          std::max(worst_position, (now.translation() - perturbed.translation()).norm());
      return true;
    };
    ASSERT_TRUE(motion::execute(b.world, motion::timeJointMove(t.arm, q0, q1, b.setup.limits),
                                b.setup.limits, drift));
    EXPECT_LT(worst_rotation, 2e-3) << "seed " << seed;
    EXPECT_LT(worst_position, 2e-5) << "seed " << seed;
    EXPECT_EQ(b.world.attachedArm(), t.arm) << "still attached: the jaws have not opened";
    EXPECT_TRUE(sim::holdsNeedle(b.world, t.arm, b.closure.min_normal_force));
    // A command to close further does not release it either.
    b.world.setJawTarget(t.arm, b.closure.close_command);
    b.world.step(20);
    EXPECT_EQ(b.world.attachedArm(), t.arm);
    EXPECT_FALSE(b.world.insertContactsOn(t.arm));
    // The jaws open: released, and their contacts are back once they are open.
    grasp::openJaws(b.world, t.arm, b.closure);
    EXPECT_EQ(b.world.attachedArm(), -1);
    EXPECT_TRUE(b.world.insertContactsOn(t.arm));
    EXPECT_FALSE(sim::holdsNeedle(b.world, t.arm, b.closure.min_normal_force));
    std::printf("seed %llu: drawn %.4f rad, through the transfer %.2e rad / %.2e mm off\n",
                static_cast<unsigned long long>(seed), applied.drawn, worst_rotation,
                1e3 * worst_position);
    ++checked;
  }
  EXPECT_GE(checked, 2);
}

// The weld's relative pose is the present one: attaching moves nothing (residual within the
// solver's tolerance), and reset() detaches and puts the contacts back.
TEST(PerturbationInjector, AttachingMovesNothingAndResetDetaches) {
  Bench b;
  const auto [s, t] = b.handoffSituation(2);
  b.place(s);
  const Pose before = inJaws(b.world, s.arm);
  b.world.attachNeedle(s.arm);
  b.world.forward();
  const mjData* d = b.world.data();
  int rows = 0;
  for (int i = 0; i < d->nefc; ++i) {
    if (d->efc_type[i] != mjCNSTR_EQUALITY) continue;
    ++rows;
    EXPECT_LT(std::abs(d->efc_pos[i]), 1e-9) << "row " << i;
  }
  EXPECT_EQ(rows, 6);  // one weld: 3 position + 3 rotation rows
  b.world.step(50);
  EXPECT_LT(rotationBetween(before, inJaws(b.world, s.arm)), 1e-4);
  EXPECT_EQ(sim::readGrip(b.world, s.arm).squeeze(), 0.0);
  b.world.reset();
  EXPECT_EQ(b.world.attachedArm(), -1);
  EXPECT_TRUE(b.world.insertContactsOn(s.arm));
  EXPECT_EQ(
      b.world.model()->eq_active[b.world.index().arm[static_cast<std::size_t>(s.arm)].attach_weld],
      0);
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
  // 0.027 rad on issue 29's softer contacts (under 0.02 before): the squeeze still undoes 3/4.
  EXPECT_LT(left, 0.035);
}

// Which release is perturbed is the referee's decision (tests/referee); the injector itself does
// nothing when disabled or in physical mode.
TEST(PerturbationInjector, NeverWhenDisabledNorInPhysicalMode) {
  Bench b;
  const auto [s, t] = b.handoffSituation(2);
  b.place(s);
  util::Rng rng(1);
  referee::EventLog log;
  const uncertainty::PerturbationSpec on_spec = paperSpec(uncertainty::PerturbationHold::kContact);
  const Pose before = b.world.needlePose();
  referee::PerturbationInjector off(uncertainty::PerturbationSpec{},
                                    referee::PerturbationMode::kInjected, rng);
  off.inject(b.world, s.arm, b.grasps, b.grasps[s.grasp].arc_angle, log);
  EXPECT_EQ(off.count(), 0);
  referee::PerturbationInjector physical(on_spec, referee::PerturbationMode::kPhysical, rng);
  EXPECT_FALSE(physical.injects());
  physical.inject(b.world, s.arm, b.grasps, b.grasps[s.grasp].arc_angle, log);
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
  TruthTracker tracker(b.world);
  Judge judge(b, s.arm);
  ExecutionContext ctx{judge.wiring(tracker), ExecutorParams{}};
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
