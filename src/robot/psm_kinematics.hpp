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
  JointLimit jaw_limit;  // opening angle between the blades, rad
  double rcm_to_wrist_offset() const;  // q3 - |wrist point| (0.4318 - 0.4162)
  double pitch_to_yaw() const;         // a6, 0.0091 m
};

const PsmGeometry& largeNeedleDriver();

enum class IkStatus {
  kOk,
  kDegenerate,     // tip position along the yaw axis, or wrist at the RCM: no unique solution
  kOutOfLimits,    // a solution exists but violates a joint limit
  kUnreachable,    // no solution (e.g. the wrist would be behind the RCM)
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
  // natural choice of the current configuration); it must be finite.
  IkResult inverse(const geometry::Pose& base_T_tip, const JointVector& hint) const;

  bool withinLimits(const JointVector& q, double tolerance = 0.0) const;
  const PsmGeometry& geometry() const { return geometry_; }

 private:
  PsmGeometry geometry_;
};

}  // namespace needlebench::robot
