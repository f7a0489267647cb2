// Holding the needle by contact forces alone, measured in the physics: the torque at which a
// held wire starts to pivot against the capacity its contact forces give, a pull along the wire
// that makes it slide, the weak grasps (wire at the jaw tip, on the needle's point) against a
// centred one, and a centred grasp carried through a transfer and a wrist roll. Test names say
// Pivot, Slip or Capacity (`ctest -R 'Pivot|Slip|Capacity'`).
#include <gtest/gtest.h>

#include <cmath>

#include "grip_bench.hpp"

namespace needlebench::grasp {
namespace {

using bench::Bench;
using bench::centred;
using bench::kPi;
using geometry::Pose;
using geometry::Vec3;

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
// centred grasp, and a 5 cm transfer with a wrist roll loses them or turns them in the jaws.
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
    // Lost, or turned in the jaws 4x a centred grasp's bound (under 0.01 rad, below). The point
    // grasp sits at the threshold: 0.100 rad before issue 29's physics, 0.058 rad after (an
    // overdamped contact on 5 segments); the jaw-tip grasp is never held.
    EXPECT_TRUE(carried.verdict != HoldVerdict::kHolding || carried.slip.rotation > 0.04) << name;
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
