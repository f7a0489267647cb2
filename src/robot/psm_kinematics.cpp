#include "robot/psm_kinematics.hpp"

#include <algorithm>
#include <cmath>

namespace needlebench::robot {

namespace {

using geometry::Mat3;
using geometry::Pose;
using geometry::Vec3;

constexpr double kPi = 3.14159265358979323846;
constexpr double kTwoPi = 2.0 * kPi;
// Lengths below this (m) count as zero when deciding degeneracy.
constexpr double kLengthEps = 1e-9;
// A solution this close to a limit (rad or m) is within it: configurations exactly at a limit
// must round-trip despite rounding.
constexpr double kLimitTolerance = 1e-9;

double finiteOr(double value, double fallback) { return std::isfinite(value) ? value : fallback; }

}  // namespace

double PsmGeometry::rcm_to_wrist_offset() const { return -(dh[2].d + dh[3].d); }

double PsmGeometry::pitch_to_yaw() const { return dh[5].a; }

const PsmGeometry& largeNeedleDriver() {
  static const PsmGeometry geometry{
      {{
          {kPi / 2, 0.0, 0.0, kPi / 2, JointType::kRevolute},       // outer_yaw
          {-kPi / 2, 0.0, 0.0, -kPi / 2, JointType::kRevolute},     // outer_pitch
          {kPi / 2, 0.0, -0.4318, 0.0, JointType::kPrismatic},      // outer_insertion
          {0.0, 0.0, 0.4162, 0.0, JointType::kRevolute},            // outer_roll
          {-kPi / 2, 0.0, 0.0, -kPi / 2, JointType::kRevolute},     // outer_wrist_pitch
          {-kPi / 2, 0.0091, 0.0, -kPi / 2, JointType::kRevolute},  // outer_wrist_yaw
          {-kPi / 2, 0.0, 0.0, kPi / 2, JointType::kRevolute},      // tool tip, fixed (q = 0)
      }},
      {{{-1.588, 1.588},
        {-0.925, 0.925},
        {0.0, 0.240},
        {-4.538, 4.538},
        {-1.396, 1.396},
        {-1.396, 1.396}}},
      {{"outer_yaw", "outer_pitch", "outer_insertion", "outer_roll", "outer_wrist_pitch",
        "outer_wrist_yaw"}},
      {-0.698, 1.396},
  };
  return geometry;
}

const char* toString(IkStatus status) {
  switch (status) {
    case IkStatus::kOk:
      return "ok";
    case IkStatus::kDegenerate:
      return "degenerate";
    case IkStatus::kOutOfLimits:
      return "out_of_limits";
    case IkStatus::kUnreachable:
      return "unreachable";
  }
  return "unknown";
}

PsmKinematics::PsmKinematics(const PsmGeometry& geometry) : geometry_(geometry) {
  for (size_t i = 0; i < geometry_.dh.size(); ++i) {
    cos_alpha_[i] = std::cos(geometry_.dh[i].alpha);
    sin_alpha_[i] = std::sin(geometry_.dh[i].alpha);
  }
}

Pose PsmKinematics::link(int row, double q) const {
  const auto i = static_cast<size_t>(row);
  const DhRow& dh = geometry_.dh[i];
  const bool prismatic = dh.type == JointType::kPrismatic;
  const double theta = prismatic ? dh.theta_offset : q + dh.theta_offset;
  const double d = prismatic ? q + dh.d : dh.d;
  const double ct = std::cos(theta);
  const double st = std::sin(theta);
  const double ca = cos_alpha_[i];
  const double sa = sin_alpha_[i];
  // Rx(alpha) Tx(a) Rz(theta) Tz(d), multiplied out.
  Pose t = Pose::Identity();
  t.linear() << ct, -st, 0.0, st * ca, ct * ca, -sa, st * sa, ct * sa, ca;
  t.translation() << dh.a, -sa * d, ca * d;
  return t;
}

Pose PsmKinematics::forward(const JointVector& q) const {
  Pose t = link(0, q(0));
  for (int i = 1; i < kArmJoints; ++i) t = t * link(i, q(i));
  return t * link(kArmJoints, 0.0);
}

std::array<Pose, 8> PsmKinematics::forwardAll(const JointVector& q) const {
  std::array<Pose, 8> frames;
  frames[0] = Pose::Identity();
  for (int i = 0; i < kArmJoints; ++i) {
    frames[static_cast<size_t>(i + 1)] = frames[static_cast<size_t>(i)] * link(i, q(i));
  }
  frames[7] = frames[6] * link(kArmJoints, 0.0);
  return frames;
}

bool PsmKinematics::withinLimits(const JointVector& q, double tolerance) const {
  for (int i = 0; i < kArmJoints; ++i) {
    const JointLimit& limit = geometry_.limits[static_cast<size_t>(i)];
    // Written so that NaN fails.
    if (!(q(i) >= limit.lower - tolerance && q(i) <= limit.upper + tolerance)) return false;
  }
  return true;
}

IkResult PsmKinematics::inverse(const Pose& base_T_tip, const JointVector& hint) const {
  IkResult result;
  const Mat3 r = base_T_tip.linear();
  const Vec3 p = base_T_tip.translation();
  if (!r.allFinite() || !p.allFinite()) {
    result.status = IkStatus::kUnreachable;
    return result;
  }

  // The tip origin is on the yaw axis x7, and shaft, palm (wrist -> tip) and x7 are all normal to
  // the pitch axis, so p minus its x7 component is along the palm: p_perp = (L cos q5 + a6) u
  // with L = q3 - rcm_to_wrist_offset() the RCM -> wrist distance.
  const Vec3 y7 = r.col(1);
  const Vec3 z7 = r.col(2);
  const Vec3 p_perp = p.dot(y7) * y7 + p.dot(z7) * z7;
  const double p_perp_norm = p_perp.norm();
  if (p_perp_norm < kLengthEps) {
    result.status = IkStatus::kDegenerate;
    return result;
  }
  // L > 0 and cos q5 > 0 need |p_perp| > a6; shorter means the wrist is behind the RCM (or
  // |q5| > pi/2), a branch this closed form does not represent.
  const double a6 = geometry_.pitch_to_yaw();
  const double margin = p_perp_norm - a6;
  if (margin < -kLengthEps) {
    result.status = IkStatus::kUnreachable;
    return result;
  }
  if (margin <= kLengthEps) {
    // The shaft would be parallel to the yaw axis: sin(q5 - pi/2) = 0, roll and yaw coupled.
    result.status = IkStatus::kDegenerate;
    return result;
  }
  const Vec3 u = p_perp / p_perp_norm;
  const Vec3 p_w = p - a6 * u;
  const double reach = p_w.norm();
  const double horizontal = std::hypot(p_w.x(), p_w.z());
  if (reach < kLengthEps || horizontal < kLengthEps) {
    // Wrist at the RCM (shaft direction free) or shaft along base y (q1 free).
    result.status = IkStatus::kDegenerate;
    return result;
  }

  JointVector q;
  // Shaft direction (sin q1 cos q2, -sin q2, -cos q1 cos q2), with cos q2 > 0.
  q(0) = std::atan2(p_w.x(), -p_w.z());
  q(1) = -std::atan2(p_w.y(), horizontal);
  q(2) = reach + geometry_.rcm_to_wrist_offset();

  // R_3_7 = Rz(q4) Rx(-pi/2)Rz(b) Rx(-pi/2)Rz(c) R_67 with b = q5 - pi/2, c = q6 - pi/2. Using
  // Rx(-pi/2)Rz(b) = Ry(b)Rx(-pi/2) and Rx(-pi)Rz(c) = Rz(-c)Rx(-pi):
  // R_3_7 R_67^T Rx(pi) = Rz(q4) Ry(b) Rz(-c), a ZYZ Euler set with sin b < 0 (|q5| < pi/2).
  const Mat3 r03 = (link(0, q(0)) * link(1, q(1)) * link(2, q(2))).linear();
  const Mat3 r67 = link(kArmJoints, 0.0).linear();
  Mat3 n = r03.transpose() * r * r67.transpose();
  n.col(1) = -n.col(1);  // times Rx(pi) = diag(1, -1, -1)
  n.col(2) = -n.col(2);
  const double sin_b_abs = std::hypot(n(0, 2), n(1, 2));
  if (sin_b_abs < kLengthEps) {
    result.status = IkStatus::kDegenerate;
    return result;
  }
  const double b = std::atan2(-sin_b_abs, n(2, 2));
  const double roll = std::atan2(-n(1, 2), -n(0, 2));
  const double g = std::atan2(-n(2, 1), n(2, 0));
  q(4) = b + kPi / 2;
  q(5) = std::remainder(kPi / 2 - g, kTwoPi);

  // Roll: the 2*pi branch nearest the hint, preferring one within limits (the range exceeds
  // 2*pi, so one always is).
  const double roll_hint = finiteOr(hint(3), 0.0);
  const JointLimit& roll_limit = geometry_.limits[3];
  // Searching around the hint clamped into the limits also finds the nearest in-limit branch
  // for a hint far outside them.
  const double clamped = std::clamp(roll_hint, roll_limit.lower, roll_limit.upper);
  const double k = std::round((clamped - roll) / kTwoPi);
  double best = roll + k * kTwoPi;
  bool best_in = false;
  for (double dk : {0.0, -1.0, 1.0}) {
    const double candidate = roll + (k + dk) * kTwoPi;
    const bool in = candidate >= roll_limit.lower - kLimitTolerance &&
                    candidate <= roll_limit.upper + kLimitTolerance;
    const bool closer = std::abs(candidate - roll_hint) < std::abs(best - roll_hint);
    if ((in && !best_in) || (in == best_in && closer)) {
      best = candidate;
      best_in = in;
    }
  }
  q(3) = best;

  result.q = q;
  result.status = withinLimits(q, kLimitTolerance) ? IkStatus::kOk : IkStatus::kOutOfLimits;
  return result;
}

}  // namespace needlebench::robot
