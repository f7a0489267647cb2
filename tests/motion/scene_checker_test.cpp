// A motion's checks: the coarse-to-fine order visits every sample once, and a MotionCheck (which
// tests only the moving geoms' pairs after its first full check) gives the verdict and the first
// collision named of a full check at every sample, colliding ones included. The candidate-pair
// sweep gives mj_collision's verdict and first collision, full and restricted.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstring>
#include <random>
#include <set>
#include <stdexcept>
#include <string>

#include "grasp/grasp_set.hpp"
#include "motion/primitives.hpp"
#include "motion/scene_checker.hpp"
#include "motion_scene.hpp"

namespace needlebench::motion {
namespace {

using geometry::Pose;
using geometry::Vec3;

TEST(SampleOrder, AlongThePathIsOneToN) {
  EXPECT_EQ(sampleOrder(4, CheckOrder::kAlongThePath), (std::vector<int>{1, 2, 3, 4}));
  EXPECT_TRUE(sampleOrder(0, CheckOrder::kAlongThePath).empty());
}

TEST(SampleOrder, CoarseToFineVisitsEverySampleOnceEndFirst) {
  EXPECT_EQ(sampleOrder(8, CheckOrder::kCoarseToFine), (std::vector<int>{8, 4, 2, 6, 1, 3, 5, 7}));
  for (int n = 1; n <= 300; ++n) {
    std::vector<int> order = sampleOrder(n, CheckOrder::kCoarseToFine);
    ASSERT_EQ(order.front(), n);
    std::sort(order.begin(), order.end());
    std::vector<int> all(static_cast<std::size_t>(n));
    for (int k = 0; k < n; ++k) all[static_cast<std::size_t>(k)] = k + 1;
    ASSERT_EQ(order, all) << "n = " << n;
  }
}

struct Fixture : MotionScene {
  SceneChecker restricted{scene};
  // The reference: mj_collision at every check.
  SceneChecker full{scene, SceneChecker::kDefaultClearance, ContactSweep::kMujoco};
  // Both arms parked, the needle between arm 0's jaws, which may not touch it: a collision.
  SceneConfiguration needleInParkedJaws() const {
    SceneConfiguration c;
    c.q = {setup.park[0], setup.park[1]};
    const Pose tip = setup.base[0] * setup.kinematics.forward(c.q[0]);
    c.needle = tip * grasps.needleToTip(grasps[0]).inverse();
    return c;
  }
};

TEST(ContactSweep, TheSceneUsesTheCandidatePairs) {
  Fixture f;
  EXPECT_EQ(f.restricted.sweep(), ContactSweep::kCandidatePairs);
  EXPECT_EQ(f.full.sweep(), ContactSweep::kMujoco);
  // No clearance leaves the sweep's boxes without slack: mj_collision decides.
  EXPECT_EQ(SceneChecker(f.scene, 0.0).sweep(), ContactSweep::kMujoco);
}

// Both arms at random joints about a random needle pose, the jaws open or closed, each arm
// allowed to touch the needle or not: the candidate pairs name the same first collision as
// mj_collision, over configurations that collide in many different ways.
TEST(ContactSweep, SameVerdictAndFirstCollisionAsMujocoAtRandomConfigurations) {
  Fixture f;
  SceneChecker pairs{f.scene};
  std::mt19937_64 rng(1217);
  std::uniform_int_distribution<int> pick(0, f.grasps.size() - 1);
  std::uniform_int_distribution<int> touch(0, 2);
  std::normal_distribution<double> n(0.0, 0.08);
  std::uniform_real_distribution<double> jaw(0.0, f.setup.jaw_open);
  int compared = 0, colliding = 0, hits_of_the_needle = 0;
  std::set<std::string> named;
  for (int attempt = 0; attempt < 2000 && compared < 1000; ++attempt) {
    const Pose needle = randomNeedlePose(rng, 0.02);
    SceneConfiguration c;
    for (int arm = 0; arm < sim::kArms; ++arm) {
      const auto ik = solveTip(f.setup, arm, needle * f.grasps.needleToTip(f.grasps[pick(rng)]),
                               f.setup.park[static_cast<std::size_t>(arm)]);
      if (!ik.ok()) break;
      c.q[static_cast<std::size_t>(arm)] = ik.q;
      for (int i = 0; i < robot::kArmJoints; ++i) c.q[static_cast<std::size_t>(arm)](i) += n(rng);
      c.jaw[static_cast<std::size_t>(arm)] = jaw(rng);
      c.touch[static_cast<std::size_t>(arm)] = static_cast<NeedleTouch>(touch(rng));
    }
    c.needle = needle;
    std::string what_mujoco, what_pairs;
    const bool free_mujoco = f.full.collisionFree(c, &what_mujoco);
    const bool free_pairs = pairs.collisionFree(c, &what_pairs);
    ASSERT_EQ(free_pairs, free_mujoco) << "configuration " << compared;
    ASSERT_EQ(what_pairs, what_mujoco) << "configuration " << compared;
    ++compared;
    if (!free_mujoco) {
      ++colliding;
      named.insert(what_mujoco);
      if (what_mujoco.find("needle") != std::string::npos) ++hits_of_the_needle;
    }
  }
  EXPECT_EQ(compared, 1000);
  EXPECT_GT(colliding, compared / 5) << colliding;
  EXPECT_LT(colliding, compared - compared / 10) << colliding;
  EXPECT_GT(hits_of_the_needle, 0);
  EXPECT_GE(named.size(), 10u) << "first collisions of few kinds";
}

// A contact-filter callback could veto pairs the list knows nothing of: with one set, the checks
// go through mj_collision (which calls it).
TEST(ContactSweep, AContactFilterCallbackIsHonoured) {
  Fixture f;
  SceneChecker pairs{f.scene};
  const SceneConfiguration c = f.needleInParkedJaws();
  ASSERT_FALSE(pairs.collisionFree(c));
  mjcb_contactfilter = [](const mjModel*, mjData*, int, int) { return 1; };  // discard every pair
  const bool free_with_callback = pairs.collisionFree(c);
  mjcb_contactfilter = nullptr;
  EXPECT_TRUE(free_with_callback);
  EXPECT_FALSE(pairs.collisionFree(c));
}

// Arm 0 holds the needle at a random pose; arm 1 sweeps from park to where it would take another
// grasp (through the needle and the other hand often enough to collide).
TEST(MotionCheck, SameVerdictAndFirstCollisionAsAFullCheckAtEverySample) {
  Fixture f;
  std::mt19937_64 rng(20261217);
  std::uniform_int_distribution<int> pick(0, f.grasps.size() - 1);
  int motions = 0, samples = 0, colliding = 0;
  for (int attempt = 0; attempt < 400 && motions < 40; ++attempt) {
    const Pose needle = randomNeedlePose(rng, 0.02);
    const auto hold =
        solveTip(f.setup, 0, needle * f.grasps.needleToTip(f.grasps[pick(rng)]), f.setup.park[0]);
    const auto take =
        solveTip(f.setup, 1, needle * f.grasps.needleToTip(f.grasps[pick(rng)]), f.setup.park[1]);
    if (!hold.ok() || !take.ok()) continue;
    SceneConfiguration c;
    c.q = {hold.q, f.setup.park[1]};
    c.jaw[1] = f.setup.jaw_open;
    c.needle = needle;
    c.touch[0] = NeedleTouch::kHand;
    if (!f.full.collisionFree(c)) continue;  // a restriction needs a clear first configuration
    ++motions;
    MotionCheck check(f.restricted, 1, false);
    ASSERT_TRUE(check.collisionFree(c));
    constexpr int kSamples = 60;
    for (int k = 1; k <= kSamples; ++k) {
      c.q[1] = f.setup.park[1] + (static_cast<double>(k) / kSamples) * (take.q - f.setup.park[1]);
      std::string what_full, what_restricted;
      const bool free_full = f.full.collisionFree(c, &what_full);
      const bool free_restricted = check.collisionFree(c, &what_restricted);
      ASSERT_EQ(free_restricted, free_full) << "motion " << motions << ", sample " << k;
      ASSERT_EQ(what_restricted, what_full) << "motion " << motions << ", sample " << k;
      ++samples;
      if (!free_full) ++colliding;
    }
  }
  EXPECT_EQ(motions, 40);
  // Sweeps into a held needle's grasp collide along the way (the open jaws reach the wire, the
  // other hand): the comparison covers colliding samples, not only clear ones.
  EXPECT_GT(colliding, samples / 10) << colliding << " of " << samples;
  EXPECT_LT(colliding, samples) << colliding << " of " << samples;
}

// The moving bodies' kinematics, redone alone, gives MuJoCo's own bits: every body, geom and site
// pose equal to a full mj_kinematics, for an arm's joint move and for a transfer (the needle
// riding on the arm).
TEST(MotionCheck, MovingKinematicsIsMujocosBitForBit) {
  Fixture f;
  std::mt19937_64 rng(7);
  std::uniform_int_distribution<int> pick(0, f.grasps.size() - 1);
  std::normal_distribution<double> n(0.0, 0.05);
  int compared = 0;
  for (int attempt = 0; attempt < 200 && compared < 400; ++attempt) {
    const bool transfer = attempt % 2 == 1;
    const Pose needle = randomNeedlePose(rng, 0.02);
    const Pose needle_T_tip = f.grasps.needleToTip(f.grasps[pick(rng)]);
    const auto hold = solveTip(f.setup, 0, needle * needle_T_tip, f.setup.park[0]);
    if (!hold.ok()) continue;
    SceneConfiguration c;
    c.q = {hold.q, f.setup.park[1]};
    c.needle = needle;
    c.touch[0] = NeedleTouch::kHand;
    if (!f.full.collisionFree(c)) continue;
    const int moving = transfer ? 0 : 1;
    MotionCheck check(f.restricted, moving, transfer);
    ASSERT_TRUE(check.collisionFree(c));
    for (int k = 0; k < 20; ++k) {
      for (int i = 0; i < robot::kArmJoints; ++i) c.q[moving](i) += n(rng);
      if (transfer) {
        c.needle = f.setup.base[0] * f.setup.kinematics.forward(c.q[0]) * needle_T_tip.inverse();
      }
      f.full.collisionFree(c);
      check.collisionFree(c);
      const mjData* a = f.full.lastData();
      const mjData* b = f.restricted.lastData();
      const mjModel* m = f.scene->checkModel();
      const auto same = [](const mjtNum* x, const mjtNum* y, int count) {
        return std::memcmp(x, y, sizeof(mjtNum) * static_cast<std::size_t>(count)) == 0;
      };
      ASSERT_TRUE(same(a->xpos, b->xpos, 3 * m->nbody)) << "sample " << k;
      ASSERT_TRUE(same(a->xquat, b->xquat, 4 * m->nbody)) << "sample " << k;
      ASSERT_TRUE(same(a->xmat, b->xmat, 9 * m->nbody)) << "sample " << k;
      ASSERT_TRUE(same(a->xipos, b->xipos, 3 * m->nbody)) << "sample " << k;
      ASSERT_TRUE(same(a->xanchor, b->xanchor, 3 * m->njnt)) << "sample " << k;
      ASSERT_TRUE(same(a->xaxis, b->xaxis, 3 * m->njnt)) << "sample " << k;
      ASSERT_TRUE(same(a->geom_xpos, b->geom_xpos, 3 * m->ngeom)) << "sample " << k;
      ASSERT_TRUE(same(a->geom_xmat, b->geom_xmat, 9 * m->ngeom)) << "sample " << k;
      ASSERT_TRUE(same(a->site_xpos, b->site_xpos, 3 * m->nsite)) << "sample " << k;
      ++compared;
    }
  }
  EXPECT_EQ(compared, 400);
}

TEST(MotionCheck, TheFilterIsRestoredAfterTheMotion) {
  Fixture f;
  SceneConfiguration c;
  c.q = {f.setup.park[0], f.setup.park[1]};
  {
    MotionCheck check(f.restricted, 1, false);
    ASSERT_TRUE(check.collisionFree(c));
  }
  // A pair of two parts that were still in the motion above, so only a full check (the filter
  // restored) sees it.
  c = f.needleInParkedJaws();
  EXPECT_FALSE(f.full.collisionFree(c));
  EXPECT_FALSE(f.restricted.collisionFree(c));
}

TEST(MotionCheck, AConfigurationThatMovesAStillPartThrows) {
  Fixture f;
  SceneConfiguration c;
  c.q = {f.setup.park[0], f.setup.park[1]};
  MotionCheck check(f.restricted, 1, false);
  ASSERT_TRUE(check.collisionFree(c));
  c.q[1](0) += 0.01;
  EXPECT_NO_THROW(check.collisionFree(c));
  c.q[0](0) += 0.01;
  EXPECT_THROW(check.collisionFree(c), std::logic_error);
  c.q[0](0) -= 0.01;
  c.needle.translation().x() += 0.001;
  EXPECT_THROW(check.collisionFree(c), std::logic_error);
  EXPECT_THROW(MotionCheck(f.restricted, 0, false), std::logic_error);  // one live at a time
}

}  // namespace
}  // namespace needlebench::motion
