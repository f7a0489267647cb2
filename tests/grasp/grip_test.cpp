// Holding the needle by contact forces alone, measured in the physics: the torque at which a
// held wire starts to pivot against the capacity its contact forces give, a pull along the wire
// that makes it slide, the weak grasps (wire at the jaw tip, on the needle's point) against a
// centred one, and a centred grasp carried through a transfer and a wrist roll. Test names say
// Pivot, Slip or Capacity (`ctest -R 'Pivot|Slip|Capacity'`).
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "grasp/closure.hpp"
#include "grasp/hold.hpp"
#include "motion/handoff.hpp"
#include "motion/primitives.hpp"
#include "sim/grip.hpp"

namespace needlebench::grasp {
namespace {

using geometry::Pose;
using geometry::Vec3;

constexpr double kPi = 3.14159265358979323846;

struct Bench {
  Bench() = default;
  explicit Bench(const sim::SceneSpec& spec)
      : scene(std::make_shared<const sim::SceneModel>(spec)) {}
  std::shared_ptr<const sim::SceneModel> scene =
      std::make_shared<const sim::SceneModel>(sim::SceneSpec{});
  motion::ArmSetup setup = motion::makeArmSetup(scene->spec());
  GraspSet grasps{GraspSetSpec::paperDefault(), scene->spec().needle.shape,
                  scene->spec().jaw.length};
  ClosureSettings closure;
  sim::World world{scene};
  double mu = scene->spec().grip.friction;
  double mu_torsion = scene->spec().grip.torsional_friction;
  double reach_x = 0.0;  // hold() only picks poses from which a transfer this far along x reaches

  // PSM1 closes on the needle with grasp g at a reachable pose near the workspace centre (drawn
  // from `seed`); returns the closure (missed when the jaws lost the wire), nullopt if no pose
  // of the ones tried is reachable.
  std::optional<ClosureReport> hold(const Grasp& g, std::uint64_t seed, Pose* needle = nullptr,
                                    const Vec3& position = Vec3::Zero()) {
    std::mt19937_64 rng(seed);
    std::normal_distribution<double> n(0.0, 1.0);
    for (int attempt = 0; attempt < 20000; ++attempt) {
      const Eigen::Quaterniond q(n(rng), n(rng), n(rng), n(rng));
      const Pose pose = geometry::makePose(position, q.normalized());
      const auto ik = motion::solveTip(setup, 0, pose * grasps.needleToTip(g), setup.park[0]);
      if (!ik.ok()) continue;
      if (reach_x > 0.0) {  // the pose reached after a transfer of reach_x along x, too
        Pose end = pose;
        end.translation().x() += reach_x;
        if (!motion::solveTip(setup, 0, end * grasps.needleToTip(g), ik.q).ok()) continue;
      }
      world.reset();
      world.setArmJoints(0, ik.q);
      world.setArmJoints(1, setup.park[1]);
      world.setJawAngle(0, motion::touchingJawAngle(grasps, g.depth) + 0.01);
      world.setNeedlePose(pose);
      world.straightenNeedle();
      world.forward();
      if (needle) *needle = pose;
      ClosureReport r = closeJaws(world, 0, grasps, closure);
      world.step(200);  // settle 0.1 s
      if (!sim::holdsNeedle(world, 0, closure.min_normal_force)) r.kind = ClosureKind::kMissed;
      return r;
    }
    return std::nullopt;
  }

  Vec3 padNormal() const { return world.toolTipPose(0).linear().col(1); }
  // The wire's direction at the contacts, in the pad plane.
  Vec3 wireDirection() const {
    const Vec3 local = world.needlePose().inverse() * sim::readGrip(world, 0).centre();
    const double phi = std::atan2(local.y(), local.x());
    Vec3 t = world.needlePose().linear() * Vec3(-std::sin(phi), std::cos(phi), 0.0);
    const Vec3 n = padNormal();
    return (t - t.dot(n) * n).normalized();
  }

  // Friction capacity against a pure couple about the pad normal: the contact points' lever about
  // the force-weighted centre (tangential friction) plus their torsional friction.
  double pivotCapacity() const {
    const sim::Grip grip = sim::readGrip(world, 0);
    const Vec3 n = padNormal(), c = grip.centre();
    double capacity = 0.0;
    for (const auto& blade : grip.blade) {
      for (const auto& contact : blade) {
        Vec3 r = contact.position - c;
        r -= r.dot(n) * n;
        capacity += (mu * r.norm() + mu_torsion) * contact.normal_force;
      }
    }
    return capacity;
  }
  double slideCapacity() const {
    const sim::Grip grip = sim::readGrip(world, 0);
    return mu * (grip.bladeForce(0) + grip.bladeForce(1));
  }

  // Ramps a wrench on the grasped segment (about the grip centre) until the needle moves in the
  // jaws: gross slip, when the wire's speed in the jaws passes 2 mm/s or 0.2 rad/s (MuJoCo's
  // soft friction lets a loaded grip creep by micrometres per second long before that). Returns
  // the load at the onset, or -1 if it never moves.
  double rampUntilMoving(const Vec3& force_dir, const Vec3& torque_dir, double rate,
                         double max_load) {
    const sim::Grip grip = sim::readGrip(world, 0);
    const int body = world.index().segment_body[static_cast<std::size_t>(grip.mainSegment())];
    const Vec3 c = grip.centre();
    const GraspReference ref = captureGrasp(world, 0, 0.004, grasps.jawLength());
    mjData* d = world.data();
    const int steps = static_cast<int>(max_load / rate / world.timestep());
    constexpr int kWindow = 20;  // steps between speed samples (10 ms)
    const double window = kWindow * world.timestep();
    Slip last;
    double onset = -1.0;
    for (int k = 1; k <= steps && onset < 0.0; ++k) {
      const double load = rate * k * world.timestep();
      const Vec3 com(d->xipos[3 * body], d->xipos[3 * body + 1], d->xipos[3 * body + 2]);
      const Vec3 f = load * force_dir;
      // The force acts at the grip centre: add the couple that moves it there from the CoM.
      const Vec3 tau = load * torque_dir + (c - com).cross(f);
      for (int j = 0; j < 3; ++j) {
        d->xfrc_applied[6 * body + j] = f(j);
        d->xfrc_applied[6 * body + 3 + j] = tau(j);
      }
      world.step();
      if (k % kWindow != 0) continue;
      const Slip s = measureSlip(world, ref);
      if ((s.position - last.position) / window > 0.002 ||
          (s.rotation - last.rotation) / window > 0.2) {
        onset = load;
      }
      last = s;
    }
    for (int j = 0; j < 6; ++j) d->xfrc_applied[6 * body + j] = 0.0;
    return onset;
  }

  // A 5 cm transfer along x with the needle held by PSM1, then a 90 deg wrist roll, watched for
  // slip and drop: whether the transfer could be planned, how far it got, and the verdict and
  // slip at the end (or where the watch stopped it).
  struct Carry {
    bool planned = false;  // the transfer was plannable (otherwise nothing moved)
    bool rolled = false;   // the transfer ran through and the roll ran
    HoldVerdict verdict = HoldVerdict::kHolding;
    Slip slip;
  };
  Carry transferAndRoll(const Pose& from, const Grasp& g) {
    Pose to = from;
    to.translation().x() += 0.05;
    const GraspReference ref = captureGrasp(world, 0, g.depth, grasps.jawLength());
    const SlipTolerance tolerance;
    HoldVerdict verdict = HoldVerdict::kHolding;
    double unheld = 0.0;
    const motion::StepMonitor watch = [&](const sim::World& w) {
      unheld = sim::holdsNeedle(w, 0, closure.min_normal_force) ? 0.0 : unheld + w.timestep();
      verdict = judgeHold(measureSlip(w, ref), unheld, tolerance);
      return verdict == HoldVerdict::kHolding;
    };
    const motion::MotionPlan transfer = motion::planCartesian(
        setup, 0, world.armJoints(0), from, to, grasps.needleToTip(g).inverse(), {});
    Carry carry;
    carry.planned = transfer.ok();
    if (!carry.planned) return carry;
    if (motion::execute(world, transfer.trajectory, setup.limits, watch)) {
      robot::JointVector roll = transfer.trajectory.q.back();
      roll(3) += 0.5 * kPi;
      motion::execute(world,
                      motion::timeJointMove(0, transfer.trajectory.q.back(), roll, setup.limits),
                      setup.limits, watch);
      carry.rolled = true;
    }
    carry.verdict = verdict;
    carry.slip = measureSlip(world, ref);
    return carry;
  }
};

Grasp centred(double tilt, double roll) {
  Grasp g;
  g.arc_angle = 0.5 * kPi;
  g.depth = 0.004;
  g.tilt = tilt;
  g.roll = roll;
  return g;
}

// A pure couple about the pad normal, ramped at 0.01 N*m/s: the wire starts to pivot within
// +-30 % of the friction capacity its contact forces give.
TEST(Capacity, PivotStartsWithinThirtyPercentOfTheContactCapacity) {
  int measured = 0;
  for (const auto& [tilt, roll, seed] :
       {std::tuple{0.0, 0.0, 1}, std::tuple{0.0, 0.5 * kPi, 2}, std::tuple{0.5236, 0.0, 3},
        std::tuple{-0.5236, 0.5 * kPi, 4}}) {
    Bench b;
    const auto closure = b.hold(centred(tilt, roll), static_cast<std::uint64_t>(seed));
    ASSERT_TRUE(closure.has_value());
    ASSERT_EQ(closure->kind, ClosureKind::kHeld) << closure->reason;
    const double capacity = b.pivotCapacity();
    const double onset = b.rampUntilMoving(Vec3::Zero(), b.padNormal(), 0.01, 3.0 * capacity);
    std::printf(
        "tilt %.2f roll %.2f: squeeze %.2f N, pivot capacity %.5f N*m, onset %.5f N*m "
        "(ratio %.2f); line formula mu N l/4 per blade %.5f N*m\n",
        tilt, roll, closure->squeeze, capacity, onset, onset / capacity,
        b.mu * closure->squeeze * b.scene->spec().jaw.width / 4.0);
    EXPECT_GT(onset, 0.7 * capacity);
    EXPECT_LT(onset, 1.3 * capacity);
    ++measured;
  }
  EXPECT_EQ(measured, 4);
}

// The jaw-stop rule that ends a closure is in seconds (ClosureSettings::still_time), not steps:
// jaws closing on nothing (the needle away, to a target they reach) stop within a few
// milliseconds of the same simulated time at 1 ms and at 0.5 ms; the former rule of 20 steps
// (10 ms at 0.5 ms), run alongside, stops them far earlier at the finer step.
TEST(Capacity, JawsClosingOnNothingStopAtTheSameTimeWhateverTheTimestep) {
  auto close = [](double dt, std::optional<double> still_time) {
    sim::SceneSpec spec;
    spec.timestep = dt;
    Bench b(spec);
    b.world.reset();
    b.world.setArmJoints(0, b.setup.park[0]);
    b.world.setArmJoints(1, b.setup.park[1]);
    b.world.setJawAngle(0, b.closure.open_command);
    b.world.forward();
    ClosureSettings to_half_open = b.closure;  // a jaw target they reach touching nothing
    to_half_open.close_command = 0.3;
    to_half_open.close_time = 1.0;
    if (still_time) to_half_open.still_time = *still_time;
    const ClosureReport r = closeJaws(b.world, 0, b.grasps, to_half_open);
    std::printf("timestep %.4f s, still %.4f s: %s, jaws stopped after %.4f s at %.4f rad\n", dt,
                to_half_open.still_time, toString(r.kind), r.settle_time, b.world.jawAngle(0));
    EXPECT_EQ(r.kind, ClosureKind::kMissed);
    EXPECT_GE(r.settle_time, to_half_open.still_time);
    EXPECT_LT(r.settle_time, 0.5);  // stopped by the rule, not the time limit
    EXPECT_NEAR(b.world.jawAngle(0), 0.3, 0.01);
    return r.settle_time;
  };
  const double coarse = close(0.001, std::nullopt);
  const double fine = close(0.0005, std::nullopt);
  const double fine_by_steps = close(0.0005, 20 * 0.0005);
  EXPECT_NEAR(fine, coarse, 0.01);
  EXPECT_GT(std::abs(fine_by_steps - coarse), 2.0 * std::abs(fine - coarse));
}

// A pull along the wire, ramped at 2 N/s: the wire slides once the pull reaches the friction of
// both blades, mu * (N1 + N2), within +-30 %.
TEST(Slip, RampedPullAlongTheWireSlides) {
  Bench b;
  const auto closure = b.hold(centred(0.0, 0.0), 5);
  ASSERT_TRUE(closure.has_value());
  ASSERT_EQ(closure->kind, ClosureKind::kHeld);
  const double capacity = b.slideCapacity();
  const double onset = b.rampUntilMoving(b.wireDirection(), Vec3::Zero(), 2.0, 3.0 * capacity);
  std::printf("slide capacity %.2f N, onset of sliding %.2f N (ratio %.2f)\n", capacity, onset,
              onset / capacity);
  EXPECT_GT(onset, 0.7 * capacity);
  EXPECT_LT(onset, 1.3 * capacity);
}

// A wire 1 mm from the jaw tip lies on the chamfered nose and is squeezed out; a grasp 2 mm of
// arc from the needle's point holds a cone at one point. Both resist pivoting far less than a
// centred grasp, and a 5 cm transfer with a wrist roll loses them.
TEST(Capacity, GraspsAtTheJawTipOrOnTheNeedlePointAreFarWeakerThanACentredOne) {
  const double roll = 0.5 * kPi;
  Bench centre_bench;
  ASSERT_EQ(centre_bench.hold(centred(0.0, roll), 7)->kind, ClosureKind::kHeld);
  const double centred_capacity = centre_bench.pivotCapacity();
  const double centred_onset = centre_bench.rampUntilMoving(Vec3::Zero(), centre_bench.padNormal(),
                                                            0.01, 3.0 * centred_capacity);
  ASSERT_GT(centred_onset, 0.0);

  Grasp at_jaw_tip = centred(0.0, roll);
  at_jaw_tip.depth = 0.001;
  Grasp on_point = centred(0.0, roll);
  const double r = centre_bench.scene->spec().needle.shape.radius;
  on_point.arc_angle = kPi - 0.002 / r;  // 2 mm of arc from the tip end
  for (const auto& [name, g] : {std::pair{"1 mm from the jaw tip", at_jaw_tip},
                                std::pair{"2 mm from the needle's point", on_point}}) {
    Bench b;
    Pose needle;
    const auto closure = b.hold(g, 7, &needle);
    ASSERT_TRUE(closure.has_value());
    // Not held at all resists nothing (onset 0). Held, it must start to move under a load below
    // the centred grasp's onset: a grasp that never moves (-1) is not weaker.
    const double onset = closure->kind == ClosureKind::kHeld
                             ? b.rampUntilMoving(Vec3::Zero(), b.padNormal(), 0.01, centred_onset)
                             : 0.0;
    ASSERT_GE(onset, 0.0) << name << ": held the centred grasp's onset load without moving";
    const double ratio = onset / centred_onset;
    std::printf("%s: %s, squeeze %.2f N, pivot onset %.5f N*m = %.3f of the centred grasp's\n",
                name, toString(closure->kind), closure->squeeze, onset, ratio);
    EXPECT_LT(ratio, 0.3) << name;
    // Placed again and carried: it slips or drops (or was never held).
    Bench carry;
    carry.reach_x = 0.05;
    const auto again = carry.hold(g, 7, &needle, Vec3(-0.025, 0.0, 0.0));
    ASSERT_TRUE(again.has_value());
    Bench::Carry carried;
    if (again->kind == ClosureKind::kHeld) {
      carried = carry.transferAndRoll(needle, g);
      ASSERT_TRUE(carried.planned) << name << ": the transfer could not be planned";
    } else {
      carried.verdict = HoldVerdict::kDropped;  // never held
    }
    std::printf("%s, carried: %s (slip %.3f mm, %.3f rad)\n", name, toString(carried.verdict),
                1e3 * carried.slip.position, carried.slip.rotation);
    EXPECT_NE(carried.verdict, HoldVerdict::kHolding) << name;
  }
}

// A centred secure grasp carries the needle through the 5 cm transfer and a 90 deg wrist roll
// with under 0.05 mm of slip at the grasp point.
TEST(Slip, CentredGraspCarriesTheNeedleThroughATransferAndARoll) {
  int carried = 0;
  for (const auto& [tilt, roll, seed] :
       {std::tuple{0.0, 0.0, 11}, std::tuple{0.0, 0.5 * kPi, 12}, std::tuple{0.5236, 0.0, 13}}) {
    Bench b;
    b.reach_x = 0.05;
    const Grasp g = centred(tilt, roll);
    const auto closure =
        b.hold(g, static_cast<std::uint64_t>(seed), nullptr, Vec3(-0.025, 0.0, 0.0));
    ASSERT_TRUE(closure.has_value());
    ASSERT_EQ(closure->kind, ClosureKind::kHeld);
    const Bench::Carry c = b.transferAndRoll(b.world.needlePose(), g);
    // Carried means moved: a transfer that cannot be planned (nothing moves) or a roll that never
    // ran proves nothing about the grasp.
    ASSERT_TRUE(c.planned) << "tilt " << tilt << " roll " << roll << ": transfer not plannable";
    std::printf("tilt %.2f roll %.2f: %s, slip %.4f mm, %.5f rad\n", tilt, roll,
                toString(c.verdict), 1e3 * c.slip.position, c.slip.rotation);
    EXPECT_TRUE(c.rolled);
    EXPECT_EQ(c.verdict, HoldVerdict::kHolding);
    EXPECT_LT(c.slip.position, 5e-5);
    EXPECT_LT(c.slip.rotation, 0.01);
    ++carried;
  }
  EXPECT_EQ(carried, 3);
}

}  // namespace
}  // namespace needlebench::grasp
