// A needle squeezed out of the jaws leaves them no faster than the work that could have driven
// it allows, and drops beside them (issue 29). Two squeeze-outs: the wire on the jaws' chamfered
// nose (a grasp 1 mm from the jaw tip, pushed out by the squeeze), and the needle's point cone
// between the pads (its taper slides out). Each is closed on, then left 0.5 s under gravity.
//
// The energy bound: the needle's kinetic energy can come only from the blades' drives (at most
// their torque limit times the angle they swept while touching it), its own bending springs at
// the start, and gravity (its mass times g times how far it fell). The speed bound follows:
// v <= sqrt(2 E / m). The travel bound: it comes down within 3 cm (horizontally) of where it
// was grasped, inside the +-3 cm workspace, as a needle dropped onto the tissue beside the jaws
// does, and rests on the table.
//
// These squeeze-outs stayed within the bounds with the old contacts too (critically damped):
// what flung 1.4 % of the committed needles was a handoff with both jaws on a bent needle, which
// tests/runner/ejection_test.cpp replays.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include <mujoco/mujoco.h>

#include "grip_bench.hpp"

namespace needlebench::grasp {
namespace {

using bench::Bench;
using bench::centred;
using bench::kPi;
using geometry::Vec3;

struct Ejection {
  bool closed = false;       // the closure ran (a pose was reachable)
  double peak_energy = 0.0;  // J, the needle's kinetic energy at its highest
  double bound = 0.0;        // J, what the drives, the springs and gravity could give it
  double peak_speed = 0.0;   // m/s, its centre of mass
  double speed_bound = 0.0;  // m/s, sqrt(2 bound / m)
  double travel = 0.0;       // m, its centre of mass from the start after 0.5 s, horizontally
  double rest_height = 0.0;  // m, its centre of mass after 0.5 s
};

// The needle's kinetic energy (its DOFs alone: its tree shares no mass with the arms').
double needleKineticEnergy(const sim::World& w) {
  const mjModel* m = w.model();
  const mjData* d = w.data();
  std::vector<mjtNum> v(static_cast<std::size_t>(m->nv), 0.0), mv(v.size());
  const int first = w.index().needle_dof;
  for (int i = first; i < m->nv; ++i) {
    if (m->dof_bodyid[i] == w.index().needle_body ||
        std::count(w.index().segment_body.begin(), w.index().segment_body.end(),
                   m->dof_bodyid[i])) {
      v[static_cast<std::size_t>(i)] = d->qvel[i];
    }
  }
  mj_mulM(m, d, mv.data(), v.data());
  return 0.5 * mju_dot(v.data(), mv.data(), m->nv);
}

double bendingEnergy(const sim::World& w) {
  const mjModel* m = w.model();
  double e = 0.0;
  for (int j = 0; j < m->njnt; ++j) {
    if (m->jnt_type[j] != mjJNT_BALL) continue;
    mjtNum dq[3];
    mju_subQuat(dq, w.data()->qpos + m->jnt_qposadr[j], m->qpos_spring + m->jnt_qposadr[j]);
    e += 0.5 * m->jnt_stiffness[j] * mju_dot3(dq, dq);
  }
  return e;
}

Vec3 needleCentreOfMass(const sim::World& w) {
  const mjModel* m = w.model();
  Vec3 c = Vec3::Zero();
  double mass = 0.0;
  for (const int b : w.index().segment_body) {
    c += m->body_mass[b] *
         Vec3(w.data()->xipos[3 * b], w.data()->xipos[3 * b + 1], w.data()->xipos[3 * b + 2]);
    mass += m->body_mass[b];
  }
  return c / mass;
}

double needleMass(const sim::World& w) {
  double mass = 0.0;
  for (const int b : w.index().segment_body) mass += w.model()->body_mass[b];
  return mass;
}

// PSM1 closes on the needle with grasp g (Bench::hold), watched step by step from the first
// step of the closure to 0.5 s after it.
Ejection squeezeOut(const Grasp& g) {
  Bench b;
  sim::World& w = b.world;
  const mjModel* m = w.model();
  const auto& arm = w.index().arm[0];
  double torque_limit = 0.0;  // N*m, each blade's drive
  for (const int a : arm.jaw_actuator) {
    torque_limit = std::max(torque_limit, std::abs(m->actuator_forcerange[2 * a + 1]));
  }
  Ejection e;
  double work = 0.0, start_bending = -1.0, lowest = 1e9, start_height = 0.0;
  Vec3 start;
  std::array<double, 2> blade{};
  w.setStepObserver([&](sim::World& world) {
    const Vec3 c = needleCentreOfMass(world);
    if (start_bending < 0.0) {
      start_bending = bendingEnergy(world);
      start = c;
      start_height = c.z();
      for (int k = 0; k < 2; ++k) blade[k] = world.data()->qpos[arm.jaw_qpos[k]];
    }
    // The drives' work: each blade's torque limit times the angle it swept while its inserts
    // touched the needle (an upper bound on what it did to the needle).
    const sim::Grip grip = sim::readGrip(world, 0);
    for (int k = 0; k < 2; ++k) {
      const double q = world.data()->qpos[arm.jaw_qpos[k]];
      if (!grip.blade[static_cast<std::size_t>(k)].empty()) {
        work += torque_limit * std::abs(q - blade[k]);
      }
      blade[k] = q;
    }
    lowest = std::min(lowest, c.z());
    e.peak_energy = std::max(e.peak_energy, needleKineticEnergy(world));
    e.peak_speed = std::max(e.peak_speed, sim::needleSpeed(world));
  });
  const auto closure = b.hold(g, 7);
  if (!closure) return e;
  e.closed = true;
  w.step(static_cast<int>(0.5 / w.timestep()) - 200);  // hold() settled 0.1 s already
  const double mass = needleMass(w);
  const double fall = mass * 9.81 * std::max(0.0, start_height - lowest);
  e.bound = work + start_bending + fall;
  e.speed_bound = std::sqrt(2.0 * e.bound / mass);
  e.travel = (needleCentreOfMass(w) - start).head<2>().norm();
  e.rest_height = needleCentreOfMass(w).z();
  std::printf(
      "%s: closure %s; peak kinetic energy %.3g J against a bound of %.3g J "
      "(drives %.3g, bending %.3g, gravity %.3g); peak speed %.3f m/s (bound %.3f); travel %.1f "
      "mm\n",
      g.depth < 0.002 ? "jaw tip" : "needle point", toString(closure->kind), e.peak_energy, e.bound,
      work, start_bending, fall, e.peak_speed, e.speed_bound, 1e3 * e.travel);
  return e;
}

Grasp atTheJawTip() {
  Grasp g = centred(0.0, 0.5 * kPi);
  g.depth = 0.001;  // on the chamfered nose (GripPhysics::nose_length 1.5 mm)
  return g;
}

Grasp onTheNeedlePoint() {
  Grasp g = centred(0.0, 0.5 * kPi);
  g.arc_angle = kPi - 0.001 / sim::SceneSpec{}.needle.shape.radius;  // 1 mm of arc from the tip
  return g;
}

TEST(Ejection, ASqueezedOutNeedleLeavesNoFasterThanTheWorkOnItAllowsAndDropsBesideTheJaws) {
  for (const Grasp& g : {atTheJawTip(), onTheNeedlePoint()}) {
    const Ejection e = squeezeOut(g);
    ASSERT_TRUE(e.closed);
    EXPECT_LE(e.peak_energy, e.bound);
    EXPECT_LE(e.peak_speed, e.speed_bound);
    EXPECT_LT(e.travel, 0.03);
    EXPECT_GT(e.rest_height, sim::SceneSpec{}.table_height);  // on the table, not through it
  }
}

}  // namespace
}  // namespace needlebench::grasp
