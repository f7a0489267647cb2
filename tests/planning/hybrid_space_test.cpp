// The OMPL side of the hybrid state space: conversions, the validity checker, the motion
// validator's two primitives, and the planner's own random draws.
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include <gtest/gtest.h>
#include <ompl/base/ScopedState.h>

#include "planning/hybrid_space.hpp"
#include "planning/planner_config.hpp"
#include "planning/random_pose.hpp"
#include "planning/synthetic_world.hpp"

namespace needlebench::planning {
namespace {

using geometry::Pose;
using geometry::Vec3;

// Records the last call so tests can see which primitive the validator asked for.
class RecordingWorld : public HybridValidity {
 public:
  bool stateValid(const HybridState& s) const override { return s.grasp != 3; }
  bool transferValid(const HybridState&, const Pose& to) const override {
    last = "transfer";
    return to.translation().x() < 0.02;
  }
  bool handoffValid(const HybridState&, int, int grasp) const override {
    last = "handoff";
    return grasp != 4;
  }
  int graspCount() const override { return 6; }
  mutable std::string last;
};

Pose poseAt(double x, double yaw) {
  return geometry::makePose(Vec3(x, 0.001, -0.002),
                            geometry::rotationAboutAxis(Vec3(0.2, 1.0, 0.3), yaw));
}

TEST(HybridSpace, OmplStateRoundTripsWithinTolerance) {
  const RecordingWorld world;
  const auto si = makeHybridSpaceInformation(world, PlannerConfig{});
  ompl::base::ScopedState<> state(si);
  const HybridState s{poseAt(0.01, 2.5), 1, 5};
  toOmplState(s, state.get());
  const HybridState back = toHybridState(state.get());
  EXPECT_TRUE(samePose(s.needle, back.needle));
  EXPECT_EQ(back.arm, 1);
  EXPECT_EQ(back.grasp, 5);
  EXPECT_TRUE(si->satisfiesBounds(state.get()));
}

TEST(HybridSpace, ValidityCheckerRejectsOutOfRangeDiscreteParts) {
  const RecordingWorld world;
  const auto si = makeHybridSpaceInformation(world, PlannerConfig{});
  ompl::base::ScopedState<> state(si);
  toOmplState(HybridState{poseAt(0.0, 0.0), 0, 2}, state.get());
  EXPECT_TRUE(si->isValid(state.get()));
  toOmplState(HybridState{poseAt(0.0, 0.0), 0, 3}, state.get());  // the world says no
  EXPECT_FALSE(si->isValid(state.get()));
  EXPECT_FALSE(hybridStateValid(world, HybridState{poseAt(0.0, 0.0), 2, 0}));
  EXPECT_FALSE(hybridStateValid(world, HybridState{poseAt(0.0, 0.0), 0, 6}));
}

TEST(HybridSpace, MotionValidatorAdmitsExactlyTheTwoPrimitives) {
  RecordingWorld world;
  const auto si = makeHybridSpaceInformation(world, PlannerConfig{});
  ompl::base::ScopedState<> a(si);
  ompl::base::ScopedState<> b(si);
  const auto check = [&](const HybridState& from, const HybridState& to) {
    world.last.clear();
    toOmplState(from, a.get());
    toOmplState(to, b.get());
    return si->checkMotion(a.get(), b.get());
  };
  const HybridState s{poseAt(0.0, 0.3), 0, 1};
  // Transfer: same arm and grasp, the needle moves.
  EXPECT_TRUE(check(s, HybridState{poseAt(0.01, 0.5), 0, 1}));
  EXPECT_EQ(world.last, "transfer");
  EXPECT_FALSE(check(s, HybridState{poseAt(0.025, 0.5), 0, 1}));  // world refuses
  // Handoff: the needle still, the other arm.
  EXPECT_TRUE(check(s, HybridState{s.needle, 1, 2}));
  EXPECT_EQ(world.last, "handoff");
  EXPECT_TRUE(check(s, HybridState{s.needle, 1, 1}));   // same grasp index, other arm
  EXPECT_FALSE(check(s, HybridState{s.needle, 1, 4}));  // world refuses
  EXPECT_FALSE(check(s, HybridState{s.needle, 1, 3}));  // receiving state invalid
  // Neither primitive: no call reaches the world's edge checks.
  EXPECT_FALSE(check(s, HybridState{poseAt(0.01, 0.3), 1, 2}));  // arm changes while moving
  EXPECT_FALSE(check(s, HybridState{s.needle, 0, 2}));           // grasp change on one arm
  EXPECT_TRUE(world.last.empty());
}

TEST(HybridSpace, PrimitiveKindUsesThePoseTolerance) {
  const HybridState s{poseAt(0.0, 0.3), 0, 1};
  HybridState near = s;
  near.arm = 1;
  near.needle.translation().x() += 0.5 * kSamePoseTolerance;
  EXPECT_EQ(primitiveKind(s, near), Primitive::kHandoff);
  near.needle.translation().x() += 2.0 * kSamePoseTolerance;
  EXPECT_FALSE(primitiveKind(s, near).has_value());
}

TEST(RandomPose, DrawsAreInRangeAndReproducible) {
  util::Rng a(3);
  util::Rng b(3);
  const Vec3 centre(0.1, -0.2, 0.05);
  double mean_w = 0.0;
  constexpr int kDraws = 20000;
  for (int i = 0; i < kDraws; ++i) {
    const Pose p = uniformPose(centre, 0.03, a);
    EXPECT_TRUE(p.matrix() == uniformPose(centre, 0.03, b).matrix());
    ASSERT_LE((p.translation() - centre).cwiseAbs().maxCoeff(), 0.03);
    ASSERT_NEAR((p.linear().transpose() * p.linear() - geometry::Mat3::Identity()).norm(), 0.0,
                1e-12);
    mean_w += std::abs(geometry::Quat(p.linear()).w()) / kDraws;
  }
  // On the unit 3-sphere w has density proportional to sqrt(1 - w^2): E|w| = 4 / (3 pi).
  constexpr double kPi = 3.14159265358979323846;
  EXPECT_NEAR(mean_w, 4.0 / (3.0 * kPi), 0.01);
  for (int n : {1, 2, 7}) {
    for (int i = 0; i < 100; ++i) {
      const int k = uniformIndex(a, n);
      ASSERT_GE(k, 0);
      ASSERT_LT(k, n);
    }
  }
  const double u = uniform01(a);
  EXPECT_GE(u, 0.0);
  EXPECT_LT(u, 1.0);
}

TEST(PlannerConfig, ValidateNamesTheBadField) {
  EXPECT_NO_THROW(PlannerConfig{}.validate());
  PlannerConfig c;
  c.range = 0.0;
  EXPECT_THROW(c.validate(), std::invalid_argument);
  c = PlannerConfig{};
  c.goal_bias = std::nan("");
  EXPECT_THROW(c.validate(), std::invalid_argument);
  c = PlannerConfig{};
  c.time_limit = std::numeric_limits<double>::infinity();  // allowed: iteration cap only
  EXPECT_NO_THROW(c.validate());
  c.handoff_attempts = 0;
  try {
    c.validate();
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("handoff_attempts"), std::string::npos);
  }
}

TEST(SyntheticWorld, TransfersCheckTheWholeWay) {
  const SyntheticWorld world{SyntheticWorldConfig{}};
  const HybridState below{geometry::makePose(Vec3(-0.02, -0.01, 0.015), geometry::Quat::Identity()),
                          0, 0};
  const Pose above = geometry::makePose(Vec3(-0.02, 0.01, 0.015), geometry::Quat::Identity());
  EXPECT_TRUE(world.stateValid(below));
  EXPECT_TRUE(world.stateValid(HybridState{above, 0, 0}));
  EXPECT_FALSE(world.transferValid(below, above));  // through the wall, above the window
  const Pose window = geometry::makePose(Vec3(-0.02, 0.01, 0.0), geometry::Quat::Identity());
  const HybridState low{geometry::makePose(Vec3(-0.02, -0.01, 0.0), geometry::Quat::Identity()), 0,
                        0};
  EXPECT_TRUE(world.transferValid(low, window));
}

}  // namespace
}  // namespace needlebench::planning
