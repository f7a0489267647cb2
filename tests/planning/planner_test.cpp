// The hybrid regrasp planner against synthetic worlds: solutions are exact primitive sequences,
// plans are reproducible from the seed alone, and failures are reported, not thrown.
#include <cmath>
#include <limits>
#include <memory>
#include <stdexcept>
#include <thread>
#include <vector>

#include <gtest/gtest.h>
#include <ompl/base/ScopedState.h>

#include "planning/hybrid_space.hpp"
#include "planning/path_simplifier.hpp"
#include "planning/planner.hpp"
#include "planning/synthetic_world.hpp"

namespace needlebench::planning {
namespace {

using geometry::Mat3;
using geometry::Pose;
using geometry::Vec3;

Pose poseAt(double x, double y, double z, double yaw = 0.0) {
  return geometry::makePose(Vec3(x, y, z), geometry::rotationAboutAxis(Vec3::UnitZ(), yaw));
}

bool sameBits(const Pose& a, const Pose& b) { return a.matrix() == b.matrix(); }

// Everything is valid inside the workspace cube except handoffs, which exist only along a chain
// of (arm, grasp) links, each in its own slab of x, so the goal takes three handoffs with
// transfers in between. Links are symmetric: handoffs are reversible, as the contract implies.
class ChainWorld : public HybridValidity {
 public:
  struct Link {
    int arm_a, grasp_a, arm_b, grasp_b;
    double x_min, x_max;
  };
  ChainWorld() {
    links_ = {{0, 0, 1, 5, -0.03, -0.015}, {1, 5, 0, 1, 0.015, 0.03}, {0, 1, 1, 6, -0.005, 0.005}};
  }
  bool stateValid(const HybridState& s) const override {
    return s.needle.translation().cwiseAbs().maxCoeff() <= 0.03;
  }
  bool transferValid(const HybridState& from, const Pose& to) const override {
    return stateValid(from) && stateValid(HybridState{to, from.arm, from.grasp});  // convex
  }
  bool handoffValid(const HybridState& from, int arm, int grasp) const override {
    const double x = from.needle.translation().x();
    for (const Link& l : links_) {
      const bool forward =
          l.arm_a == from.arm && l.grasp_a == from.grasp && l.arm_b == arm && l.grasp_b == grasp;
      const bool backward =
          l.arm_b == from.arm && l.grasp_b == from.grasp && l.arm_a == arm && l.grasp_a == grasp;
      if ((forward || backward) && x >= l.x_min && x <= l.x_max) {
        return true;
      }
    }
    return false;
  }
  int graspCount() const override { return 10; }

 private:
  std::vector<Link> links_;
};

class EmptyWorld : public HybridValidity {
 public:
  bool stateValid(const HybridState&) const override { return true; }
  bool transferValid(const HybridState&, const Pose&) const override { return true; }
  bool handoffValid(const HybridState&, int, int) const override { return true; }
  int graspCount() const override { return 0; }
};

// Each edge is exactly one primitive and passes the world's checks and the OMPL validator.
void expectPrimitiveEdges(const HybridPath& path, const HybridValidity& world,
                          const PlannerConfig& config) {
  ASSERT_FALSE(path.states.empty());
  ASSERT_EQ(path.primitives.size() + 1, path.states.size());
  EXPECT_TRUE(pathValid(path, world));
  const ompl::base::SpaceInformationPtr si = makeHybridSpaceInformation(world, config);
  ompl::base::ScopedState<> s1(si);
  ompl::base::ScopedState<> s2(si);
  for (size_t i = 0; i < path.primitives.size(); ++i) {
    const HybridState& a = path.states[i];
    const HybridState& b = path.states[i + 1];
    EXPECT_TRUE(world.stateValid(b)) << "state " << i + 1;
    if (path.primitives[i] == Primitive::kHandoff) {
      EXPECT_TRUE(sameBits(a.needle, b.needle)) << "handoff " << i << " moves the needle";
      EXPECT_NE(a.arm, b.arm);
      EXPECT_TRUE(world.handoffValid(a, b.arm, b.grasp)) << "edge " << i;
    } else {
      EXPECT_EQ(a.arm, b.arm);
      EXPECT_EQ(a.grasp, b.grasp);
      EXPECT_FALSE(sameBits(a.needle, b.needle)) << "empty transfer " << i;
      EXPECT_TRUE(world.transferValid(a, b.needle)) << "edge " << i;
    }
    toOmplState(a, s1.get());
    toOmplState(b, s2.get());
    EXPECT_TRUE(si->checkMotion(s1.get(), s2.get())) << "edge " << i;
  }
}

void expectEndpoints(const HybridPath& path, const HybridState& start, const HybridState& goal) {
  ASSERT_FALSE(path.states.empty());
  const HybridState& first = path.states.front();
  const HybridState& last = path.states.back();
  EXPECT_TRUE(sameBits(first.needle, start.needle));
  EXPECT_EQ(first.arm, start.arm);
  EXPECT_EQ(first.grasp, start.grasp);
  EXPECT_TRUE(sameBits(last.needle, goal.needle));
  EXPECT_EQ(last.arm, goal.arm);
  EXPECT_EQ(last.grasp, goal.grasp);
}

void expectSamePath(const HybridPath& a, const HybridPath& b) {
  ASSERT_EQ(a.states.size(), b.states.size());
  ASSERT_EQ(a.primitives, b.primitives);
  for (size_t i = 0; i < a.states.size(); ++i) {
    EXPECT_TRUE(sameBits(a.states[i].needle, b.states[i].needle)) << "state " << i;
    EXPECT_EQ(a.states[i].arm, b.states[i].arm);
    EXPECT_EQ(a.states[i].grasp, b.states[i].grasp);
  }
}

PlannerConfig testConfig() {
  PlannerConfig config;
  config.time_limit = 30.0;  // generous: tests must not depend on the clock
  return config;
}

// Arm 0 must change grasp 0 -> 2: only via arm 1, only in the handoff zone beyond the wall.
struct ParityProblem {
  HybridState start{poseAt(-0.02, -0.02, 0.0), 0, 0};
  HybridState goal{poseAt(-0.015, -0.02, 0.005, 0.5), 0, 2};
};

TEST(PlanRegrasp, RegraspOnOneArmTakesTwoHandoffsThroughTheWall) {
  const SyntheticWorld world{SyntheticWorldConfig{}};
  const ParityProblem p;
  for (const bool simplify : {false, true}) {
    PlannerConfig config = testConfig();
    config.simplify = simplify;
    util::Rng rng(1);
    const PlanResult r = planRegrasp(p.start, p.goal, world, config, rng);
    ASSERT_TRUE(r.solved) << r.failure;
    EXPECT_TRUE(r.failure.empty());
    EXPECT_GE(r.path.handoffs(), 2);
    EXPECT_EQ(r.path.handoffs() % 2, 0);  // parity: only even counts return to arm 0
    expectEndpoints(r.path, p.start, p.goal);
    expectPrimitiveEdges(r.path, world, config);
  }
}

TEST(PlanRegrasp, ChainNeedsThreeHandoffsInTheirRegions) {
  const ChainWorld world;
  const HybridState start{poseAt(0.0, 0.0, 0.0), 0, 0};
  const HybridState goal{poseAt(0.02, 0.01, -0.01, 1.0), 1, 6};
  for (const NearestNeighborsKind nn :
       {NearestNeighborsKind::kLinear, NearestNeighborsKind::kGnat}) {
    PlannerConfig config = testConfig();
    config.nearest_neighbors = nn;
    for (std::uint64_t seed = 0; seed < 5; ++seed) {
      util::Rng rng(seed);
      const PlanResult r = planRegrasp(start, goal, world, config, rng);
      ASSERT_TRUE(r.solved) << r.failure << " seed " << seed;
      EXPECT_EQ(r.path.handoffs(), 3);
      expectEndpoints(r.path, start, goal);
      expectPrimitiveEdges(r.path, world, config);
    }
  }
}

TEST(PlanRegrasp, HandoffAtTheStartPoseNeedsNoTransfer) {
  const ChainWorld world;
  const HybridState start{poseAt(-0.02, 0.0, 0.0), 0, 0};
  const HybridState goal{start.needle, 1, 5};
  util::Rng rng(3);
  const PlanResult r = planRegrasp(start, goal, world, testConfig(), rng);
  ASSERT_TRUE(r.solved);
  ASSERT_EQ(r.path.states.size(), 2u);
  EXPECT_EQ(r.path.primitives[0], Primitive::kHandoff);
  expectEndpoints(r.path, start, goal);
}

TEST(PlanRegrasp, StartEqualToGoalIsAOneStatePath) {
  const ChainWorld world;
  const HybridState s{poseAt(0.01, 0.0, 0.0), 0, 3};
  util::Rng rng(0);
  const PlanResult r = planRegrasp(s, s, world, testConfig(), rng);
  ASSERT_TRUE(r.solved);
  EXPECT_EQ(r.path.states.size(), 1u);
  EXPECT_TRUE(r.path.primitives.empty());
}

TEST(PlanRegrasp, SameSeedGivesTheSamePath) {
  const SyntheticWorld world{SyntheticWorldConfig{}};
  const ParityProblem p;
  for (const NearestNeighborsKind nn :
       {NearestNeighborsKind::kLinear, NearestNeighborsKind::kGnat}) {
    PlannerConfig config = testConfig();
    config.nearest_neighbors = nn;
    util::Rng rng_a(42);
    util::Rng rng_b(42);
    const PlanResult a = planRegrasp(p.start, p.goal, world, config, rng_a);
    const PlanResult b = planRegrasp(p.start, p.goal, world, config, rng_b);
    ASSERT_TRUE(a.solved);
    EXPECT_EQ(a.iterations, b.iterations);
    expectSamePath(a.path, b.path);
    EXPECT_EQ(rng_a(), rng_b());  // and the same number of draws
  }
}

TEST(PlanRegrasp, EarlierPlansDoNotChangeTheResult) {
  const SyntheticWorld world{SyntheticWorldConfig{}};
  const ChainWorld chain;
  const ParityProblem p;
  const PlannerConfig config = testConfig();
  util::Rng fresh(7);
  const PlanResult alone = planRegrasp(p.start, p.goal, world, config, fresh);

  util::Rng other(99);
  const PlanResult before =
      planRegrasp(HybridState{poseAt(0.0, 0.0, 0.0), 0, 0},
                  HybridState{poseAt(0.02, 0.01, -0.01), 1, 6}, chain, config, other);
  ASSERT_TRUE(before.solved);
  util::Rng again(7);
  const PlanResult after = planRegrasp(p.start, p.goal, world, config, again);
  expectSamePath(alone.path, after.path);
}

TEST(PlanRegrasp, ConcurrentPlansMatchSequentialOnes) {
  const ParityProblem p;
  const PlannerConfig config = testConfig();
  constexpr int kThreads = 4;
  std::vector<PlanResult> sequential(kThreads);
  std::vector<PlanResult> concurrent(kThreads);
  for (int i = 0; i < kThreads; ++i) {
    const SyntheticWorld world{SyntheticWorldConfig{}};
    util::Rng rng(static_cast<std::uint64_t>(100 + i));
    sequential[static_cast<size_t>(i)] = planRegrasp(p.start, p.goal, world, config, rng);
  }
  std::vector<std::thread> threads;
  for (int i = 0; i < kThreads; ++i) {
    threads.emplace_back([&, i]() {
      const SyntheticWorld world{SyntheticWorldConfig{}};  // one instance per thread
      util::Rng rng(static_cast<std::uint64_t>(100 + i));
      concurrent[static_cast<size_t>(i)] = planRegrasp(p.start, p.goal, world, config, rng);
    });
  }
  for (std::thread& t : threads) {
    t.join();
  }
  for (int i = 0; i < kThreads; ++i) {
    ASSERT_TRUE(sequential[static_cast<size_t>(i)].solved);
    expectSamePath(sequential[static_cast<size_t>(i)].path,
                   concurrent[static_cast<size_t>(i)].path);
  }
}

TEST(PlanRegrasp, UnreachableGraspTimesOut) {
  const SyntheticWorld world{SyntheticWorldConfig{}};
  // Each handoff flips both the arm and the grasp parity: arm 0 never gets an odd grasp back.
  const HybridState start{poseAt(-0.02, -0.02, 0.0), 0, 0};
  const HybridState goal{poseAt(-0.02, 0.02, 0.0), 0, 1};
  PlannerConfig config;
  config.time_limit = 0.2;
  util::Rng rng(5);
  const PlanResult r = planRegrasp(start, goal, world, config, rng);
  EXPECT_FALSE(r.solved);
  EXPECT_EQ(r.failure, "timeout");
  EXPECT_GT(r.iterations, 0);
  EXPECT_LT(r.planning_time, config.time_limit + 0.5);
  EXPECT_TRUE(r.path.states.empty());
}

TEST(PlanRegrasp, IterationCapIsReproducible) {
  const SyntheticWorld world{SyntheticWorldConfig{}};
  const HybridState start{poseAt(-0.02, -0.02, 0.0), 0, 0};
  const HybridState goal{poseAt(-0.02, 0.02, 0.0), 0, 1};
  PlannerConfig config = testConfig();
  config.max_iterations = 300;
  util::Rng rng_a(5);
  util::Rng rng_b(5);
  const PlanResult a = planRegrasp(start, goal, world, config, rng_a);
  const PlanResult b = planRegrasp(start, goal, world, config, rng_b);
  EXPECT_FALSE(a.solved);
  EXPECT_EQ(a.failure, "iteration limit");
  EXPECT_EQ(a.iterations, 300);
  EXPECT_EQ(rng_a(), rng_b());
}

TEST(PlanRegrasp, WithoutATimeLimitEveryOutcomeIsReproducible) {
  const SyntheticWorld world{SyntheticWorldConfig{}};
  const HybridState start{poseAt(-0.02, -0.02, 0.0), 0, 0};
  const HybridState goal{poseAt(-0.02, 0.02, 0.0), 0, 1};
  PlannerConfig config;
  config.time_limit = std::numeric_limits<double>::infinity();
  config.max_iterations = 2000;
  util::Rng rng(8);
  const PlanResult r = planRegrasp(start, goal, world, config, rng);
  EXPECT_EQ(r.failure, "iteration limit");
  EXPECT_EQ(r.iterations, 2000);
}

TEST(PlanRegrasp, BadConfigThrows) {
  const SyntheticWorld world{SyntheticWorldConfig{}};
  const ParityProblem p;
  PlannerConfig config;
  config.handoff_probability = 1.5;
  util::Rng rng(0);
  EXPECT_THROW(planRegrasp(p.start, p.goal, world, config, rng), std::invalid_argument);
}

TEST(PlanRegrasp, InvalidEndpointsAreReported) {
  const SyntheticWorld world{SyntheticWorldConfig{}};
  const ParityProblem p;
  const PlannerConfig config = testConfig();
  util::Rng rng(0);
  HybridState outside = p.start;
  outside.needle.translation() = Vec3(0.1, 0.0, 0.0);
  EXPECT_EQ(planRegrasp(outside, p.goal, world, config, rng).failure, "invalid start");
  EXPECT_EQ(planRegrasp(p.start, outside, world, config, rng).failure, "invalid goal");
  HybridState wrong_arm = p.start;
  wrong_arm.grasp = 7;  // arm 0 cannot hold grasp 7
  EXPECT_EQ(planRegrasp(wrong_arm, p.goal, world, config, rng).failure, "invalid start");
  for (const auto& [arm, grasp] :
       {std::pair{2, 0}, std::pair{-1, 0}, std::pair{0, 10}, std::pair{0, -1}}) {
    const HybridState bad{p.start.needle, arm, grasp};
    const PlanResult r = planRegrasp(bad, p.goal, world, config, rng);
    EXPECT_FALSE(r.solved);
    EXPECT_EQ(r.failure, "invalid start") << arm << " " << grasp;
  }
  const EmptyWorld no_grasps;
  EXPECT_EQ(planRegrasp(p.start, p.goal, no_grasps, config, rng).failure, "invalid start");
}

TEST(PlanRegrasp, SimplificationKeepsPrimitivesAndNeverAddsHandoffs) {
  const SyntheticWorld world{SyntheticWorldConfig{}};
  const ParityProblem p;
  PlannerConfig raw_config = testConfig();
  raw_config.simplify = false;
  PlannerConfig simple_config = testConfig();
  for (std::uint64_t seed = 0; seed < 10; ++seed) {
    util::Rng rng_raw(seed);
    util::Rng rng_simple(seed);
    const PlanResult raw = planRegrasp(p.start, p.goal, world, raw_config, rng_raw);
    const PlanResult simple = planRegrasp(p.start, p.goal, world, simple_config, rng_simple);
    ASSERT_TRUE(raw.solved && simple.solved);
    EXPECT_LE(simple.path.handoffs(), raw.path.handoffs());
    EXPECT_LE(simple.path.states.size(), raw.path.states.size());
    expectEndpoints(simple.path, p.start, p.goal);
    expectPrimitiveEdges(simple.path, world, simple_config);
    expectSamePath(simplifyPath(raw.path, world), simple.path);
  }
}

TEST(GenerateProblem, DrawsValidDistinctEndpointsReproducibly) {
  const SyntheticWorld world{SyntheticWorldConfig{}};
  const PlannerConfig config;
  util::Rng rng_a(11);
  util::Rng rng_b(11);
  for (int i = 0; i < 50; ++i) {
    const std::optional<RegraspProblem> a = generateProblem(world, config, rng_a);
    const std::optional<RegraspProblem> b = generateProblem(world, config, rng_b);
    ASSERT_TRUE(a && b);
    EXPECT_TRUE(world.stateValid(a->start));
    EXPECT_TRUE(world.stateValid(a->goal));
    EXPECT_TRUE(a->start.arm != a->goal.arm || a->start.grasp != a->goal.grasp);
    EXPECT_LE(a->start.needle.translation().cwiseAbs().maxCoeff(), config.workspace_half_extent);
    EXPECT_TRUE(sameBits(a->start.needle, b->start.needle));
    EXPECT_TRUE(sameBits(a->goal.needle, b->goal.needle));
  }
  const EmptyWorld no_grasps;
  EXPECT_FALSE(generateProblem(no_grasps, config, rng_a).has_value());
  SyntheticWorldConfig blocked;
  blocked.wall_half_thickness = 1.0;  // the wall fills the workspace
  blocked.window_half_height = 0.0;
  EXPECT_FALSE(generateProblem(SyntheticWorld(blocked), config, rng_a, 100).has_value());
}

}  // namespace
}  // namespace needlebench::planning
