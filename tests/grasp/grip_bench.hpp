// A test bench for the grip (tests/grasp): one PSM closing on the needle at a reachable pose,
// the capacities its contact forces give, a ramped load until the wire moves in the jaws, and a
// transfer with a wrist roll under the hold rules. Shared by grip_test and ejection_test.
#pragma once

#include <gtest/gtest.h>

#include <cmath>
#include <optional>
#include <random>

#include "grasp/closure.hpp"
#include "grasp/hold.hpp"
#include "motion/handoff.hpp"
#include "motion/primitives.hpp"
#include "sim/grip.hpp"

namespace needlebench::grasp::bench {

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

inline Grasp centred(double tilt, double roll) {
  Grasp g;
  g.arc_angle = 0.5 * kPi;
  g.depth = 0.004;
  g.tilt = tilt;
  g.roll = roll;
  return g;
}

}  // namespace needlebench::grasp::bench
