// Whether a grasp keeps the needle where it took it. The slip of the needle in an arm's jaws is
// measured in the physics against a reference captured when the grasp was established; the
// rules that turn slip and lost contact into trial outcomes (I: slipped, D: dropped) are plain
// functions of those measurements. The same measurement, across a release, is the "snap" of the
// paper's Fig. 1: how the needle moves in the receiving jaws when the other jaws let go.
#pragma once

#include "geometry/needle_arc.hpp"
#include "geometry/pose.hpp"
#include "sim/world.hpp"

namespace needlebench::grasp {

// YAML grasp.slip_position / slip_rotation / drop_time.
struct SlipTolerance {
  double position = 0.001;  // m, displacement of the grasped wire point in the jaws
  double rotation = 0.1;    // rad, rotation of the needle in the jaws
  // s without any arm holding the needle before it counts as dropped: a blade that loses the
  // wire for a few milliseconds (it settles after a jolt) has not dropped it.
  double drop_time = 0.02;
};

// Where the needle sits in an arm's jaws: tool tip (true) to needle, and the wire point between
// the pads in the needle frame.
struct GraspReference {
  int arm = -1;
  geometry::Pose tip_T_needle = geometry::Pose::Identity();
  geometry::Vec3 grasp_point = geometry::Vec3::Zero();
};

// The reference now: the grasp point is the pads' contact centre, or the point between the jaws
// at the wire's nominal depth when nothing touches.
GraspReference captureGrasp(const sim::World& world, int arm, double nominal_depth_from_tip,
                            double jaw_length);

struct Slip {
  double position = 0;  // m
  double rotation = 0;  // rad
};
// How far the needle has moved in the jaws since `ref` (tip_T_needle_now: the same arm's now).
Slip slipBetween(const GraspReference& ref, const geometry::Pose& tip_T_needle_now);
Slip measureSlip(const sim::World& world, const GraspReference& ref);

enum class HoldVerdict { kHolding, kSlipped, kDropped };
const char* toString(HoldVerdict v);
// D when no arm has held the needle for drop_time; I when the watched grasp slipped beyond the
// tolerance (either component); otherwise holding. Dropping outranks slipping.
HoldVerdict judgeHold(const Slip& slip, double time_without_holder, const SlipTolerance& tolerance);

// A relative motion of the needle in the jaws, split onto the needle's axes at the grasp point:
// Z_p (normal to the needle plane), R_p (radial) and T_p (tangent). Shares are the squared
// components of the unit rotation axis (they sum to 1; all 0 for no rotation).
struct AxisSplit {
  double angle = 0;  // rad
  double normal = 0, radial = 0, tangent = 0;
  double displacement = 0;  // m, of the grasp point
};
// Motion from tip_T_needle `before` to `after`, split in the needle frame at arc angle `phi`.
AxisSplit splitRelativeMotion(const geometry::Pose& before, const geometry::Pose& after,
                              const geometry::NeedleShape& shape, double phi);

}  // namespace needlebench::grasp
