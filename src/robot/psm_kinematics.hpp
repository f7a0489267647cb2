// Kinematics of a dVRK patient-side manipulator (PSM) with the large needle driver.
//
// Modified DH (Craig): T(i-1 -> i) = Rx(alpha) Tx(a) Rz(theta) Tz(d). Frames are expressed in the
// arm's base frame, whose origin is the remote centre of motion (RCM). The tool-tip frame is DH
// row 7: its origin lies on the wrist-yaw axis, x7 is that axis, z7 points along the jaws.
// Source: sawIntuitiveResearchKit share/kinematic/psm.json and
// share/tool/LARGE_NEEDLE_DRIVER_400006.json.
#pragma once

#include <array>
#include <string>

#include <Eigen/Core>

#include "geometry/pose.hpp"

namespace needlebench::robot {

constexpr int kArmJoints = 6;
using JointVector = Eigen::Matrix<double, kArmJoints, 1>;

enum class JointType { kRevolute, kPrismatic };

struct DhRow {
  double alpha;
  double a;
  double d;             // for a prismatic joint: the offset added to q
  double theta_offset;  // for a revolute joint: the offset added to q
  JointType type;
};

struct JointLimit {
  double lower;
  double upper;
};

// The PSM's DH parameters, limits and joint names (naming contract: psmN_<name>).
struct PsmGeometry {
  std::array<DhRow, 7> dh;  // rows 1..6 are joints, row 7 the fixed tool tip
  std::array<JointLimit, kArmJoints> limits;
  std::array<const char*, kArmJoints> joint_names;
  JointLimit jaw_limit;                // opening angle between the blades, rad
  double rcm_to_wrist_offset() const;  // q3 - |wrist point| (0.4318 - 0.4162)
  double pitch_to_yaw() const;         // a6, 0.0091 m
};

const PsmGeometry& largeNeedleDriver();

enum class IkStatus {
  kOk,
  kDegenerate,   // tip position along the yaw axis, or wrist at the RCM: no unique solution
  kOutOfLimits,  // a solution exists but violates a joint limit
  kUnreachable,  // no solution (e.g. the wrist would be behind the RCM)
};
const char* toString(IkStatus status);

struct IkResult {
  IkStatus status = IkStatus::kUnreachable;
  JointVector q = JointVector::Zero();  // the solution, also filled when kOutOfLimits
  bool ok() const { return status == IkStatus::kOk; }
};

// Stateless kinematics of one arm in its base (RCM) frame.
class PsmKinematics {
 public:
  explicit PsmKinematics(const PsmGeometry& geometry = largeNeedleDriver());

  // base_T_tip for joint values q.
  geometry::Pose forward(const JointVector& q) const;
  // base_T_frame_i for i in 0..7 (0 = base, 7 = tool tip).
  std::array<geometry::Pose, 8> forwardAll(const JointVector& q) const;

  // Closed-form inverse kinematics. `hint` selects the 2*pi branch of the roll joint (and is the
  // natural choice of the current configuration); it must be finite (a non-finite hint(3) is
  // read as 0).
  //
  // Only the solution with the wrist ahead of the RCM (q3 > rcm_to_wrist_offset()) and
  // |q5| < pi/2 is represented. Its tip positions satisfy |p projected off x7| > a6; a pose with
  // that projection shorter than a6 (e.g. from q3 in [0, 0.0156), wrist behind the RCM) is
  // kUnreachable. kDegenerate when the projection is ~0 (p parallel to x7), ~a6 (shaft parallel
  // to the yaw axis, sin(q5 - pi/2) ~ 0), or the wrist is at the RCM or on the base y axis
  // (q1 undefined). q is filled for kOk and kOutOfLimits and zero otherwise; never NaN.
  // The closed form assumes the joint structure (alphas, offsets) of largeNeedleDriver(); only the
  // lengths are read from the geometry.
  IkResult inverse(const geometry::Pose& base_T_tip, const JointVector& hint) const;

  bool withinLimits(const JointVector& q, double tolerance = 0.0) const;
  const PsmGeometry& geometry() const { return geometry_; }

 private:
  // T(i-1 -> i) for DH row `row` (0-based) and joint value q (0 for the fixed tip row).
  geometry::Pose link(int row, double q) const;

  PsmGeometry geometry_;
  // cos/sin of each row's alpha, computed once: FK is on the planner's hot path.
  std::array<double, 7> cos_alpha_{};
  std::array<double, 7> sin_alpha_{};
};

}  // namespace needlebench::robot
