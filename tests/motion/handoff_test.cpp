// Handoffs in the physics: a closure beside the wire misses, and a batch of scripted handoffs
// ends held at the planned grasps. Counts are exact for the fixed seed. (Holding, slip and
// capacity: tests/grasp.)
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "grasp/closure.hpp"
#include "motion/handoff.hpp"
#include "motion_scene.hpp"
#include "sim/grip.hpp"

namespace needlebench::motion {
namespace {

using geometry::Pose;
using geometry::Vec3;

constexpr int kHandoffs = 100;

struct Fixture : MotionScene {
  grasp::ClosureSettings closure;
  SceneChecker checker{scene};
  sim::World world{scene};
};

// Finds a needle pose where `arm` holds grasp index `hold` and the other arm can take `take`.
struct Scripted {
  Pose needle;
  int hold = -1;
  int take = -1;
  HandoffPlan plan;
};

std::optional<Scripted> findHandoff(Fixture& f, int arm, std::mt19937_64& rng) {
  std::uniform_int_distribution<int> pick(0, f.grasps.size() - 1);
  for (int attempt = 0; attempt < 2000; ++attempt) {
    Scripted s;
    s.needle = randomNeedlePose(rng, 0.02);
    s.hold = pick(rng);
    s.take = pick(rng);
    if (std::abs(f.grasps[s.hold].arc_angle - f.grasps[s.take].arc_angle) < 0.6) continue;
    if (!placeHeldNeedle(f.world, f.setup, f.grasps, f.closure, arm, f.grasps[s.hold], s.needle)) {
      continue;
    }
    SceneConfiguration c;
    c.q = {f.world.armJoints(0), f.world.armJoints(1)};
    c.needle = s.needle;
    c.touch[static_cast<std::size_t>(arm)] = NeedleTouch::kHand;
    if (!f.checker.collisionFree(c)) continue;
    s.plan = planHandoff(f.setup, 1 - arm, f.world.armJoints(1 - arm), f.world.armJoints(arm),
                         s.needle, f.grasps.needleToTip(f.grasps[s.take]), &f.checker);
    if (s.plan.ok()) return s;
  }
  return std::nullopt;
}

TEST(Grasp, ClosingShortOfTheWireIsMissedAndDoesNotCarry) {
  Fixture f;
  std::mt19937_64 rng(5);
  auto s = findHandoff(f, 0, rng);
  ASSERT_TRUE(s.has_value());
  // Stop the receiving jaws 6 mm short along their axis: the wire lies 2 mm beyond their tip.
  Pose beside = f.grasps.needleToTip(f.grasps[s->take]);
  beside = beside * geometry::makePose(Vec3(0.0, 0.0, -0.006), geometry::Mat3::Identity());
  const HandoffPlan plan = planHandoff(f.setup, 1, f.world.armJoints(1), f.world.armJoints(0),
                                       s->needle, beside, nullptr);
  ASSERT_TRUE(plan.ok()) << plan.detail;
  const HandoffResult r = runHandoff(f.world, f.setup, plan, 1, f.grasps, f.closure);
  EXPECT_EQ(r.closure.kind, grasp::ClosureKind::kMissed) << r.closure.reason;
  EXPECT_FALSE(sim::holdsNeedle(f.world, 1, f.closure.min_normal_force));
  EXPECT_FALSE(r.released);
  // Not carried: when PSM1 lets go too, nothing holds the needle: it drops away from PSM2's
  // jaws (freely, or onto a link below, but not with them).
  const Pose before = f.world.toolTipPose(1).inverse() * f.world.needlePose();
  grasp::openJaws(f.world, 0, f.closure);
  f.world.step(static_cast<int>(0.3 / f.world.timestep()));
  const Pose after = f.world.toolTipPose(1).inverse() * f.world.needlePose();
  EXPECT_FALSE(sim::holdsNeedle(f.world, 1, f.closure.min_normal_force));
  EXPECT_GT((after.translation() - before.translation()).norm(), 0.003);
}

TEST(Handoff, HundredScriptedHandoffsEndHeldAtThePlannedGrasp) {
  Fixture f;
  std::mt19937_64 rng(2020);
  int good = 0, total = 0;
  double sim_time = 0.0;
  long steps = 0;
  std::string failures;
  for (int i = 0; i < kHandoffs; ++i) {
    const int giver = i % 2;
    auto s = findHandoff(f, giver, rng);
    ASSERT_TRUE(s.has_value());
    const HandoffResult r = runHandoff(f.world, f.setup, s->plan, 1 - giver, f.grasps, f.closure);
    ++total;
    sim_time += f.world.time();
    steps += f.world.stepCount();
    const Pose planned = f.grasps.needleToTip(f.grasps[s->take]);
    const Pose actual = f.world.needlePose().inverse() * f.world.toolTipPose(1 - giver);
    const auto err = geometry::poseError(planned, actual);
    const bool ok = r.closure.kind == grasp::ClosureKind::kHeld && r.released &&
                    sim::holdsNeedle(f.world, 1 - giver, f.closure.min_normal_force) &&
                    err.position < 1e-3 && err.rotation < 0.05;
    if (ok) {
      ++good;
    } else {
      failures += "  #" + std::to_string(i) + ": " + grasp::toString(r.closure.kind) + " " +
                  r.closure.reason + " err " + std::to_string(err.position * 1e3) + " mm " +
                  std::to_string(err.rotation) + " rad\n";
    }
  }
  std::printf(
      "scripted handoffs: %d/%d held at the planned grasp (%.1f s simulated, %ld steps)\n%s", good,
      total, sim_time, steps, failures.c_str());
  EXPECT_GE(good, 98);
}

// The hand-over point the trackers are told of (ExecutionContext::runHandoff): before the giving
// jaws open both arms are where they were at the grasp and the receiving jaws hold the wire; the
// release hook comes after the retreat, with the giving tip backed off.
TEST(Handoff, GiverOpensHookComesBeforeTheRetreat) {
  Fixture f;
  std::mt19937_64 rng(7);
  for (int i = 0; i < 4; ++i) {
    const int giver = i % 2;
    auto s = findHandoff(f, giver, rng);
    ASSERT_TRUE(s.has_value());
    const Pose giving_tip_at_start = f.world.toolTipPose(giver);
    int opens = 0, releases = 0;
    Pose tip_at_open = Pose::Identity(), tip_at_release = Pose::Identity();
    bool receiver_held_at_open = false;
    HandoffHooks hooks;
    hooks.before_giver_opens = [&](const sim::World& w) {
      ++opens;
      EXPECT_EQ(releases, 0);
      tip_at_open = w.toolTipPose(giver);
      receiver_held_at_open = sim::holdsNeedle(w, 1 - giver, f.closure.min_normal_force);
    };
    hooks.after_release = [&](sim::World& w, const grasp::ClosureReport&) {
      ++releases;
      tip_at_release = w.toolTipPose(giver);
    };
    const HandoffResult r =
        runHandoff(f.world, f.setup, s->plan, 1 - giver, f.grasps, f.closure, hooks);
    ASSERT_EQ(r.closure.kind, grasp::ClosureKind::kHeld) << "handoff " << i;
    EXPECT_EQ(opens, 1);
    EXPECT_EQ(releases, 1);
    EXPECT_TRUE(receiver_held_at_open);
    // The giving arm held still through the receiver's approach and closure (servo error only),
    // then backed off the wire by the retreat (planned 2 mm or more).
    const double moved_before_open =
        (tip_at_open.translation() - giving_tip_at_start.translation()).norm();
    const double moved_by_retreat =
        (tip_at_release.translation() - tip_at_open.translation()).norm();
    EXPECT_LT(moved_before_open, 0.5e-3) << "handoff " << i;
    EXPECT_GT(moved_by_retreat, 2e-3) << "handoff " << i;
  }
}

// Tool localization's lever (ExecutionContext::runHandoff): a receiving arm whose base is 2.3 mm
// from where the robot believes it reaches beside the planned grasp, unless at the pre-grasp its
// approach is planned again through the arm as it is (here the true setup, standing in for an
// exact tool localization made there): then it takes the planned grasp.
TEST(Handoff, ApproachReplannedAtThePregraspThroughTheTrueArmTakesThePlannedGrasp) {
  Fixture as_believed, relocalized;  // the same scripted handoffs: the same seeds
  std::mt19937_64 rng_a(11), rng_b(11);
  const Pose base_error =
      geometry::makePose(Vec3(0.0015, -0.0015, 0.001), geometry::Mat3::Identity());
  int compared = 0, replanned = 0;
  double error_as_believed = 0.0, worst_relocalized = 0.0;
  for (int i = 0; i < 6; ++i) {
    const int giver = i % 2, receiver = 1 - giver;
    auto a = findHandoff(as_believed, giver, rng_a);
    auto b = findHandoff(relocalized, giver, rng_b);
    ASSERT_TRUE(a.has_value() && b.has_value());
    ArmSetup believed = as_believed.setup;
    believed.base[static_cast<std::size_t>(receiver)] =
        base_error * believed.base[static_cast<std::size_t>(receiver)];
    const Pose needle_T_tip = as_believed.grasps.needleToTip(as_believed.grasps[a->take]);
    const HandoffPlan plan = planHandoff(believed, receiver, as_believed.world.armJoints(receiver),
                                         as_believed.world.armJoints(giver), a->needle,
                                         needle_T_tip, &as_believed.checker);
    if (!plan.ok()) continue;
    EXPECT_TRUE(plan.needle.isApprox(a->needle));
    EXPECT_TRUE(plan.needle_T_tip.isApprox(needle_T_tip));
    auto grasp_error = [&](const sim::World& w) {
      const Pose actual = w.needlePose().inverse() * w.toolTipPose(receiver);
      return geometry::poseError(needle_T_tip, actual).position;
    };
    auto jaws_at_grasp = [&](double* out) {
      HandoffHooks h;
      h.before_giver_opens = [&, out](const sim::World& at) { *out = grasp_error(at); };
      return h;
    };
    double e_a = 1.0, e_b = 1.0;
    HandoffHooks hooks_a = jaws_at_grasp(&e_a);
    const HandoffResult ra = runHandoff(as_believed.world, believed, plan, receiver,
                                        as_believed.grasps, as_believed.closure, hooks_a);
    HandoffHooks hooks_b = jaws_at_grasp(&e_b);
    hooks_b.at_pregrasp = [&](sim::World& w, HandoffPlan& p) {
      std::string why;
      const bool ok = replanApproach(relocalized.setup, receiver, w.armJoints(receiver),
                                     w.armJoints(giver), &relocalized.checker, p, &why);
      EXPECT_TRUE(ok) << why;
      replanned += ok ? 1 : 0;
    };
    const HandoffResult rb = runHandoff(relocalized.world, believed, plan, receiver,
                                        relocalized.grasps, relocalized.closure, hooks_b);
    ASSERT_EQ(rb.closure.kind, grasp::ClosureKind::kHeld) << "handoff " << i;
    ++compared;
    // Not held: the jaws closed beside the wire (counted as the whole shift's error).
    error_as_believed += ra.closure.kind == grasp::ClosureKind::kHeld ? e_a : 2.3e-3;
    worst_relocalized = std::max(worst_relocalized, e_b);
  }
  ASSERT_GE(compared, 4);
  EXPECT_EQ(replanned, compared);
  std::printf(
      "grasp error at the closure: as believed %.2f mm mean, replanned at the pre-grasp "
      "%.2f mm worst (%d handoffs)\n",
      1e3 * error_as_believed / compared, 1e3 * worst_relocalized, compared);
  EXPECT_GT(error_as_believed / compared, 1.2e-3);
  EXPECT_LT(worst_relocalized, 0.6e-3);
}

}  // namespace
}  // namespace needlebench::motion
