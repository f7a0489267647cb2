// The hold rules as plain functions: slip between two poses, the I/D verdict, and the split of a
// relative motion onto the needle's axes at the grasp point. No simulation.
#include <gtest/gtest.h>

#include <cmath>

#include "grasp/hold.hpp"

namespace needlebench::grasp {
namespace {

using geometry::Pose;
using geometry::Vec3;

constexpr double kPi = 3.14159265358979323846;

GraspReference reference() {
  GraspReference ref;
  ref.arm = 0;
  ref.tip_T_needle = geometry::makePose(Vec3(0.001, -0.002, 0.01),
                                        geometry::rotationAboutAxis(Vec3(1, 2, 3), 0.4));
  ref.grasp_point = Vec3(0.0125, 0.0, 0.0);  // on the circle, needle frame
  return ref;
}

TEST(HoldRules, SlipOfAPivotAboutTheGraspPointIsPureRotation) {
  const GraspReference ref = reference();
  // Turn the needle by 0.05 rad about an axis through the grasp point (tip frame).
  const Vec3 p = ref.tip_T_needle * ref.grasp_point;
  const Pose now = geometry::rotateAboutWorldAxis(ref.tip_T_needle, p, Vec3(0, 1, 0), 0.05);
  const Slip s = slipBetween(ref, now);
  EXPECT_NEAR(s.rotation, 0.05, 1e-12);
  EXPECT_LT(s.position, 1e-15);
}

TEST(HoldRules, SlipAlongTheJawsIsPureDisplacement) {
  const GraspReference ref = reference();
  Pose now = ref.tip_T_needle;
  now.translation() += Vec3(0.0, 0.0, 0.0007);
  const Slip s = slipBetween(ref, now);
  EXPECT_NEAR(s.position, 0.0007, 1e-15);
  EXPECT_LT(s.rotation, 1e-12);
}

TEST(HoldRules, DroppedOutranksSlippedAndBothNeedTheirThresholds) {
  const SlipTolerance tol;  // 1 mm, 0.1 rad, 20 ms
  EXPECT_EQ(judgeHold({0.0, 0.0}, 0.0, tol), HoldVerdict::kHolding);
  EXPECT_EQ(judgeHold({0.0009, 0.099}, 0.019, tol), HoldVerdict::kHolding);
  EXPECT_EQ(judgeHold({0.0011, 0.0}, 0.0, tol), HoldVerdict::kSlipped);
  EXPECT_EQ(judgeHold({0.0, 0.11}, 0.0, tol), HoldVerdict::kSlipped);
  EXPECT_EQ(judgeHold({0.0, 0.0}, 0.02, tol), HoldVerdict::kDropped);
  EXPECT_EQ(judgeHold({0.5, 3.0}, 1.0, tol), HoldVerdict::kDropped);
}

TEST(HoldRules, RelativeMotionSplitsOntoTheNeedleAxesAtTheGraspPoint) {
  const geometry::NeedleShape shape;
  const double phi = 0.5 * kPi;
  const Pose before = reference().tip_T_needle;
  const Pose frame = geometry::arcFrame(shape, phi);  // x T_p, y -R_p, z Z_p (needle frame)
  struct Case {
    Vec3 axis_in_frame;
    double normal, radial, tangent;
  };
  for (const Case& c :
       {Case{Vec3::UnitZ(), 1, 0, 0}, Case{Vec3::UnitY(), 0, 1, 0}, Case{Vec3::UnitX(), 0, 0, 1},
        Case{Vec3(1, 0, 1).normalized(), 0.5, 0, 0.5}}) {
    // The needle turned by 0.2 rad about that axis through the grasp point, in its own frame.
    const Vec3 axis = frame.linear() * c.axis_in_frame;
    const Pose motion =
        geometry::rotateAboutWorldAxis(Pose::Identity(), frame.translation(), axis, 0.2);
    const AxisSplit split = splitRelativeMotion(before, before * motion, shape, phi);
    EXPECT_NEAR(split.angle, 0.2, 1e-12);
    EXPECT_NEAR(split.normal, c.normal, 1e-12);
    EXPECT_NEAR(split.radial, c.radial, 1e-12);
    EXPECT_NEAR(split.tangent, c.tangent, 1e-12);
    EXPECT_LT(split.displacement, 1e-15);
  }
  const AxisSplit none = splitRelativeMotion(before, before, shape, phi);
  EXPECT_EQ(none.angle, 0.0);
  EXPECT_EQ(none.normal + none.radial + none.tangent, 0.0);
}

}  // namespace
}  // namespace needlebench::grasp
