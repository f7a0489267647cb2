// Path simplification: shorter, never more handoffs, every edge still one valid primitive.
#include <vector>

#include <gtest/gtest.h>

#include "planning/hybrid_space.hpp"
#include "planning/path_simplifier.hpp"

namespace needlebench::planning {
namespace {

using geometry::Pose;
using geometry::Vec3;

// Free space, except transfers with grasp 0 may not cross x = 0 and arm 1 may not hold grasp 9.
class SplitWorld : public HybridValidity {
 public:
  bool stateValid(const HybridState& s) const override { return !(s.arm == 1 && s.grasp == 9); }
  bool transferValid(const HybridState& from, const Pose& to) const override {
    return from.grasp != 0 || (from.needle.translation().x() < 0.0) == (to.translation().x() < 0.0);
  }
  bool handoffValid(const HybridState&, int, int) const override { return true; }
  int graspCount() const override { return 10; }
};

Pose at(double x, double y = 0.0) {
  return geometry::makePose(Vec3(x, y, 0.0), geometry::Quat::Identity());
}

HybridPath makePath(std::vector<HybridState> states) {
  HybridPath path;
  path.states = std::move(states);
  for (size_t i = 0; i + 1 < path.states.size(); ++i) {
    path.primitives.push_back(*primitiveKind(path.states[i], path.states[i + 1]));
  }
  return path;
}

TEST(SimplifyPath, MergesTransfersAndDropsAHandoffDetour) {
  const SplitWorld world;
  // Transfers with grasp 2 on arm 0, a detour through arm 1 and back to the same grasp.
  const HybridPath path = makePath({{at(-0.02), 0, 2},
                                    {at(-0.01), 0, 2},
                                    {at(0.0, 0.01), 0, 2},
                                    {at(0.0, 0.01), 1, 5},
                                    {at(0.01, 0.01), 1, 5},
                                    {at(0.01, 0.01), 0, 2},
                                    {at(0.02), 0, 2}});
  ASSERT_TRUE(pathValid(path, world));
  const HybridPath simple = simplifyPath(path, world);
  ASSERT_EQ(simple.states.size(), 2u);
  EXPECT_EQ(simple.primitives[0], Primitive::kTransfer);
  EXPECT_EQ(simple.handoffs(), 0);
  EXPECT_TRUE(simple.states.back().needle.matrix() == path.states.back().needle.matrix());
  EXPECT_TRUE(pathValid(simple, world));
}

TEST(SimplifyPath, KeepsHandoffsTheWorldNeeds) {
  const SplitWorld world;
  // Grasp 0 cannot cross x = 0 itself, so the detour through grasp 5 on arm 1 must stay; the
  // transfers on either side merge.
  const HybridPath path = makePath({{at(-0.03), 0, 0},
                                    {at(-0.02), 0, 0},
                                    {at(-0.01), 0, 0},
                                    {at(-0.01), 1, 5},
                                    {at(0.0), 1, 5},
                                    {at(0.01), 1, 5},
                                    {at(0.01), 0, 0},
                                    {at(0.02), 0, 0},
                                    {at(0.03), 0, 0}});
  ASSERT_TRUE(pathValid(path, world));
  const HybridPath simple = simplifyPath(path, world);
  EXPECT_EQ(simple.handoffs(), 2);
  EXPECT_EQ(simple.states.size(), 6u);
  EXPECT_TRUE(pathValid(simple, world));
}

TEST(SimplifyPath, DropsAnImmediateHandoffThereAndBack) {
  const SplitWorld world;
  const HybridPath path =
      makePath({{at(-0.01), 0, 0}, {at(-0.01), 1, 5}, {at(-0.01), 0, 0}, {at(-0.01), 1, 6}});
  ASSERT_TRUE(pathValid(path, world));
  const HybridPath simple = simplifyPath(path, world);
  ASSERT_EQ(simple.states.size(), 2u);
  EXPECT_EQ(simple.states[1].grasp, 6);
  EXPECT_EQ(simple.handoffs(), 1);
  EXPECT_TRUE(pathValid(simple, world));
}

TEST(SimplifyPath, ReplacesThreeHandoffsBetweenArmsByOne) {
  const SplitWorld world;
  const HybridPath path = makePath({{at(-0.02), 0, 2},
                                    {at(-0.02), 1, 5},
                                    {at(-0.01), 1, 5},
                                    {at(-0.01), 0, 3},
                                    {at(0.0), 0, 3},
                                    {at(0.0), 1, 6},
                                    {at(0.02), 1, 6}});
  ASSERT_TRUE(pathValid(path, world));
  ASSERT_EQ(path.handoffs(), 3);
  const HybridPath simple = simplifyPath(path, world);
  EXPECT_EQ(simple.handoffs(), 1);
  ASSERT_EQ(simple.states.size(), 3u);
  EXPECT_EQ(simple.primitives[0], Primitive::kHandoff);  // at the first pose
  EXPECT_TRUE(simple.states.front().needle.matrix() == path.states.front().needle.matrix());
  EXPECT_TRUE(simple.states.back().needle.matrix() == path.states.back().needle.matrix());
  EXPECT_TRUE(pathValid(simple, world));
}

TEST(SimplifyPath, HandsOffAtTheLastPoseWhenTheFirstWillNotDo) {
  const SplitWorld world;
  // Ends with grasp 0, which cannot cross x = 0: handing off at the start would need it to.
  const HybridPath path = makePath({{at(-0.01), 1, 4},
                                    {at(-0.01), 0, 1},
                                    {at(0.005), 0, 1},
                                    {at(0.005), 1, 5},
                                    {at(0.02), 1, 5},
                                    {at(0.02), 0, 0}});
  ASSERT_TRUE(pathValid(path, world));
  ASSERT_EQ(path.handoffs(), 3);
  const HybridPath simple = simplifyPath(path, world);
  ASSERT_EQ(simple.states.size(), 3u);
  EXPECT_EQ(simple.primitives, (std::vector<Primitive>{Primitive::kTransfer, Primitive::kHandoff}));
  EXPECT_TRUE(pathValid(simple, world));
}

TEST(PathValid, RejectsEdgesThatAreNotPrimitives) {
  const SplitWorld world;
  HybridPath moving_handoff = makePath({{at(-0.01), 0, 0}, {at(-0.01), 1, 5}});
  moving_handoff.states[1].needle = at(-0.005);
  EXPECT_FALSE(pathValid(moving_handoff, world));
  HybridPath wrong_label = makePath({{at(-0.01), 0, 0}, {at(-0.02), 0, 0}});
  wrong_label.primitives[0] = Primitive::kHandoff;
  EXPECT_FALSE(pathValid(wrong_label, world));
  EXPECT_FALSE(pathValid(makePath({{at(0.0), 1, 9}}), world));  // invalid start state
  EXPECT_FALSE(pathValid(HybridPath{}, world));
}

}  // namespace
}  // namespace needlebench::planning
