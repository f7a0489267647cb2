// sim::ImplicitStepper against mj_step: two worlds, one stepped by each, take the same commands
// through a grasp, a carry with the other arm moving, a release, a fall and a fast spin; after
// every step their states are the same bits (positions, velocities, accelerations, the velocity
// derivative and its factor, the contacts and the constraint forces).
#include <gtest/gtest.h>

#include <cstring>
#include <random>
#include <string>

#include "grasp/grasp_set.hpp"
#include "motion/handoff.hpp"
#include "motion/primitives.hpp"
#include "sim/implicit_step.hpp"
#include "sim/world.hpp"

namespace needlebench::sim {
namespace {

using geometry::Pose;

struct Twins {
  std::shared_ptr<const SceneModel> scene = std::make_shared<const SceneModel>(SceneSpec{});
  motion::ArmSetup setup = motion::makeArmSetup(scene->spec());
  grasp::GraspSet grasps{grasp::GraspSetSpec::paperDefault(), scene->spec().needle.shape,
                         scene->spec().jaw.length};
  World sparse{scene};
  World mujoco{scene, StepMethod::kMujoco};
  int steps = 0, max_contacts = 0;

  template <class Command>
  void both(Command command) {
    command(sparse);
    command(mujoco);
  }
  // Steps both n times; the first step whose states differ fails the test.
  void step(int n) {
    for (int i = 0; i < n; ++i) {
      sparse.step();
      mujoco.step();
      ++steps;
      const std::string differs = firstDifference();
      ASSERT_TRUE(differs.empty()) << differs << " differs after step " << steps;
      max_contacts = std::max(max_contacts, sparse.data()->ncon);
    }
  }
  std::string firstDifference() const {
    const mjModel* m = sparse.model();
    const mjData* a = sparse.data();
    const mjData* b = mujoco.data();
    const auto same = [](const auto* x, const auto* y, int count) {
      return std::memcmp(x, y, sizeof(*x) * static_cast<std::size_t>(count)) == 0;
    };
    if (a->time != b->time) return "time";
    if (!same(a->qpos, b->qpos, m->nq)) return "qpos";
    if (!same(a->qvel, b->qvel, m->nv)) return "qvel";
    if (!same(a->act, b->act, m->na)) return "act";
    if (!same(a->qacc, b->qacc, m->nv)) return "qacc";
    if (!same(a->qacc_warmstart, b->qacc_warmstart, m->nv)) return "qacc_warmstart";
    if (!same(a->qDeriv, b->qDeriv, m->nD)) return "qDeriv";
    if (!same(a->qLU, b->qLU, m->nD)) return "qLU";
    if (!same(a->D_colind, b->D_colind, m->nD)) return "D_colind";
    if (a->ncon != b->ncon) return "ncon";
    for (int i = 0; i < a->ncon; ++i) {
      if (!same(a->contact[i].pos, b->contact[i].pos, 3) ||
          a->contact[i].dist != b->contact[i].dist) {
        return "contact " + std::to_string(i);
      }
    }
    if (a->nefc != b->nefc) return "nefc";
    if (!same(a->efc_force, b->efc_force, a->nefc)) return "efc_force";
    if (!same(a->qfrc_constraint, b->qfrc_constraint, m->nv)) return "qfrc_constraint";
    for (int w = 0; w < mjNWARNING; ++w) {
      if (a->warning[w].number != b->warning[w].number) return "warning " + std::to_string(w);
    }
    return "";
  }
};

TEST(ImplicitStepper, MirrorsTheScene) {
  const SceneModel scene{SceneSpec{}};
  EXPECT_TRUE(ImplicitStepper(scene.model()).mirrorsMujoco());
  mjModel* euler = mj_copyModel(nullptr, scene.model());
  euler->opt.integrator = mjINT_EULER;
  EXPECT_FALSE(ImplicitStepper(euler).mirrorsMujoco());  // steps by mj_step
  mj_deleteModel(euler);
}

TEST(ImplicitStepper, SameBitsAsMjStepThroughAGraspACarryAReleaseAndASpin) {
  Twins t;
  // PSM1 closes on the needle with the first grasp of the set at a reachable pose.
  std::mt19937_64 rng(2022);
  std::normal_distribution<double> n(0.0, 1.0);
  const grasp::Grasp g = t.grasps[0];
  Pose needle;
  robot::JointVector q0;
  bool found = false;
  for (int attempt = 0; attempt < 2000 && !found; ++attempt) {
    const Eigen::Quaterniond q(n(rng), n(rng), n(rng), n(rng));
    needle = geometry::makePose(geometry::Vec3(-0.01, 0.0, 0.0), q.normalized());
    const auto ik = motion::solveTip(t.setup, 0, needle * t.grasps.needleToTip(g), t.setup.park[0]);
    if (ik.ok()) {
      q0 = ik.q;
      found = true;
    }
  }
  ASSERT_TRUE(found);
  const double touching = motion::touchingJawAngle(t.grasps, g.depth);
  t.both([&](World& w) {
    w.setArmJoints(0, q0);
    w.setArmJoints(1, t.setup.park[1]);
    w.setJawAngle(0, touching + 0.01);
    w.setNeedlePose(needle);
    w.straightenNeedle();
    w.forward();
    w.setJawTarget(0, 0.0);
  });
  t.step(300);  // the jaws close on the wire and settle
  // Carry: PSM1 moves every joint while PSM2 swings toward it.
  const robot::JointVector to0 = q0 + robot::JointVector::Constant(0.05);
  robot::JointVector to1 = t.setup.park[1];
  to1(0) += 0.3;
  to1(1) -= 0.2;
  for (int k = 1; k <= 20; ++k) {
    const double s = k / 20.0;
    t.both([&](World& w) {
      w.setServoTarget(0, q0 + s * (to0 - q0));
      w.setServoTarget(1, t.setup.park[1] + s * (to1 - t.setup.park[1]));
    });
    t.step(50);
  }
  // Release: the needle falls out of the opening jaws.
  t.both([](World& w) { w.setJawTarget(0, 0.6); });
  t.step(400);
  // A fast spin in free flight, far from everything (the gyroscopic terms the derivative holds).
  t.both([&](World& w) {
    w.setNeedlePose(geometry::makePose(geometry::Vec3(0.0, 0.0, 0.05), needle.linear()));
    w.forward();
    mjData* d = w.data();
    const int dof = w.index().needle_dof;
    d->qvel[dof + 3] = 300.0;
    d->qvel[dof + 4] = -200.0;
    d->qvel[dof + 5] = 100.0;
  });
  t.step(300);
  EXPECT_EQ(t.steps, 2000);
  EXPECT_GE(t.max_contacts, 4) << "the grasp held the wire by contacts";
}

}  // namespace
}  // namespace needlebench::sim
