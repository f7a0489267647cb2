#include "robot/psm_kinematics.hpp"

#include <cmath>
#include <cstring>
#include <iostream>
#include <limits>
#include <random>

#include <gtest/gtest.h>

namespace needlebench::robot {
namespace {

using geometry::Mat3;
using geometry::Pose;
using geometry::Vec3;

constexpr double kPi = 3.14159265358979323846;
constexpr double kTight = 1e-12;

Mat3 rotX(double angle) { return Eigen::AngleAxisd(angle, Vec3::UnitX()).toRotationMatrix(); }
Mat3 rotY(double angle) { return Eigen::AngleAxisd(angle, Vec3::UnitY()).toRotationMatrix(); }
Mat3 rotZ(double angle) { return Eigen::AngleAxisd(angle, Vec3::UnitZ()).toRotationMatrix(); }

JointVector makeQ(double q1, double q2, double q3, double q4, double q5, double q6) {
  JointVector q;
  q << q1, q2, q3, q4, q5, q6;
  return q;
}

// Uniform in the joint limits, except insertion in [q3_min, q3_max].
JointVector randomConfig(std::mt19937_64& rng, double q3_min = 0.02, double q3_max = 0.24) {
  const PsmGeometry& g = largeNeedleDriver();
  JointVector q;
  for (int i = 0; i < kArmJoints; ++i) {
    const JointLimit& limit = g.limits[static_cast<size_t>(i)];
    std::uniform_real_distribution<double> dist(limit.lower, limit.upper);
    q(i) = dist(rng);
  }
  q(2) = std::uniform_real_distribution<double>(q3_min, q3_max)(rng);
  return q;
}

Vec3 shaftDirection(const JointVector& q) {
  return Vec3(std::sin(q(0)) * std::cos(q(1)), -std::sin(q(1)), -std::cos(q(0)) * std::cos(q(1)));
}

TEST(PsmGeometry, LargeNeedleDriverValues) {
  const PsmGeometry& g = largeNeedleDriver();
  EXPECT_NEAR(g.rcm_to_wrist_offset(), 0.0156, 1e-15);
  EXPECT_DOUBLE_EQ(g.pitch_to_yaw(), 0.0091);
  EXPECT_STREQ(g.joint_names[0], "outer_yaw");
  EXPECT_STREQ(g.joint_names[2], "outer_insertion");
  EXPECT_STREQ(g.joint_names[5], "outer_wrist_yaw");
  EXPECT_EQ(g.dh[2].type, JointType::kPrismatic);
  EXPECT_DOUBLE_EQ(g.limits[2].upper, 0.240);
  EXPECT_DOUBLE_EQ(g.jaw_limit.lower, -0.698);
  EXPECT_DOUBLE_EQ(g.jaw_limit.upper, 1.396);
  EXPECT_STREQ(toString(IkStatus::kOutOfLimits), "out_of_limits");
}

TEST(PsmKinematics, WithinLimits) {
  const PsmKinematics kin;
  EXPECT_TRUE(kin.withinLimits(makeQ(0, 0, 0.1, 0, 0, 0)));
  EXPECT_TRUE(kin.withinLimits(makeQ(1.588, -0.925, 0.24, 4.538, -1.396, 1.396)));
  EXPECT_FALSE(kin.withinLimits(makeQ(0, 0, -0.001, 0, 0, 0)));
  EXPECT_TRUE(kin.withinLimits(makeQ(0, 0, -0.001, 0, 0, 0), 0.01));
  EXPECT_FALSE(kin.withinLimits(makeQ(0, 0, 0.1, 0, 0, std::nan(""))));
}

TEST(PsmKinematics, ZeroConfigurationTipRotation) {
  const PsmKinematics kin;
  Mat3 expected;
  expected << 0, 1, 0, 1, 0, 0, 0, 0, -1;
  const Pose tip = kin.forward(JointVector::Zero());
  EXPECT_TRUE(tip.linear().isApprox(expected, kTight)) << tip.linear();
  EXPECT_LT((tip.linear() - expected).cwiseAbs().maxCoeff(), kTight);
}

TEST(PsmKinematics, ForwardMatchesForwardAll) {
  const PsmKinematics kin;
  std::mt19937_64 rng(1);
  for (int trial = 0; trial < 100; ++trial) {
    const JointVector q = randomConfig(rng);
    const auto frames = kin.forwardAll(q);
    EXPECT_TRUE(frames[0].isApprox(Pose::Identity()));
    const auto err = geometry::poseError(kin.forward(q), frames[7]);
    EXPECT_LT(err.position, kTight);
    EXPECT_LT(err.rotation, kTight);
  }
}

TEST(PsmKinematics, ShaftDirection) {
  const PsmKinematics kin;
  std::mt19937_64 rng(2);
  for (int trial = 0; trial < 1000; ++trial) {
    const JointVector q = randomConfig(rng, 0.0, 0.24);
    const auto frames = kin.forwardAll(q);
    const Vec3 shaft = shaftDirection(q);
    EXPECT_LT((frames[3].linear().col(2) - shaft).norm(), kTight);
    EXPECT_LT((frames[4].linear().col(2) - shaft).norm(), kTight);  // roll axis is the shaft
  }
}

// Origins along the chain, as the IK assumes them.
TEST(PsmKinematics, FrameOriginsAlongShaftAndWrist) {
  const PsmKinematics kin;
  std::mt19937_64 rng(3);
  for (int trial = 0; trial < 1000; ++trial) {
    const JointVector q = randomConfig(rng, 0.0, 0.24);
    const auto f = kin.forwardAll(q);
    const Vec3 shaft = shaftDirection(q);
    EXPECT_LT(f[1].translation().norm(), kTight);  // joints 1, 2 through the RCM
    EXPECT_LT(f[2].translation().norm(), kTight);
    EXPECT_LT((f[3].translation() - (q(2) - 0.4318) * shaft).norm(), kTight);
    EXPECT_LT((f[4].translation() - (q(2) - 0.0156) * shaft).norm(), kTight);  // the wrist
    EXPECT_LT((f[5].translation() - f[4].translation()).norm(), kTight);  // pitch axis at wrist
    EXPECT_LT((f[6].translation() - (f[5].translation() + 0.0091 * f[5].linear().col(0))).norm(),
              kTight);
    EXPECT_LT((f[7].translation() - f[6].translation()).norm(), kTight);      // tip on the yaw axis
    EXPECT_LT((f[7].linear().col(0) + f[6].linear().col(2)).norm(), kTight);  // x7 = -z6
  }
}

// Each step of the closed-form derivation, checked on FK frames.
TEST(PsmKinematics, InverseDerivationSteps) {
  const PsmKinematics kin;
  std::mt19937_64 rng(4);
  for (int trial = 0; trial < 1000; ++trial) {
    const JointVector q = randomConfig(rng);
    const auto f = kin.forwardAll(q);
    const Vec3 shaft = f[4].linear().col(2);
    const Vec3 z5 = f[5].linear().col(2);
    const Vec3 x5 = f[5].linear().col(0);  // palm direction, wrist -> tip
    const Vec3 z6 = f[6].linear().col(2);
    // Shaft, palm and yaw axis all lie in the plane normal to the pitch axis.
    EXPECT_LT(std::abs(z5.dot(shaft)), kTight);
    EXPECT_LT(std::abs(z5.dot(x5)), kTight);
    EXPECT_LT(std::abs(z5.dot(z6)), kTight);
    EXPECT_LT(std::abs(x5.dot(z6)), kTight);
    // Palm direction from the tip pose alone, and its length (L cos q5 + a6 > a6).
    const Mat3 r = f[7].linear();
    const Vec3 p = f[7].translation();
    const Vec3 p_perp = p.dot(r.col(1)) * r.col(1) + p.dot(r.col(2)) * r.col(2);
    EXPECT_LT((p_perp.normalized() - x5).norm(), 1e-11);
    EXPECT_NEAR(p_perp.norm(), (q(2) - 0.0156) * std::cos(q(4)) + 0.0091, kTight);
    // Wrist point and the first three joints.
    const Vec3 p_w = p - 0.0091 * p_perp.normalized();
    EXPECT_LT((p_w - f[4].translation()).norm(), kTight);
    EXPECT_NEAR(std::atan2(p_w.x(), -p_w.z()), q(0), 1e-10);
    EXPECT_NEAR(-std::atan2(p_w.y(), std::hypot(p_w.x(), p_w.z())), q(1), 1e-10);
    EXPECT_NEAR(p_w.norm() + 0.4318 - 0.4162, q(2), kTight);
    // Wrist rotation: R_3_7 R_67^T = Rz(q4) Ry(b) Rz(-c) Rx(-pi).
    const double b = q(4) - kPi / 2;
    const double c = q(5) - kPi / 2;
    const Mat3 r37 = f[3].linear().transpose() * r;
    const Mat3 r67 = f[6].linear().transpose() * r;
    const Mat3 m = r37 * r67.transpose();
    const Mat3 expected = rotZ(q(3)) * rotY(b) * rotZ(-c) * rotX(-kPi);
    EXPECT_LT((m - expected).cwiseAbs().maxCoeff(), kTight);
    EXPECT_LT((r67 - rotX(-kPi / 2) * rotZ(kPi / 2)).cwiseAbs().maxCoeff(), kTight);
    // ZYZ extraction with sin b < 0.
    const Mat3 n = m * rotX(kPi);
    const double b_ik = std::atan2(-std::hypot(n(0, 2), n(1, 2)), n(2, 2));
    const double q4_ik = std::atan2(-n(1, 2), -n(0, 2));
    const double g_ik = std::atan2(-n(2, 1), n(2, 0));
    EXPECT_NEAR(b_ik, b, 1e-10);
    EXPECT_NEAR(std::remainder(q4_ik - q(3), 2 * kPi), 0.0, 1e-10);
    EXPECT_NEAR(std::remainder(kPi / 2 - g_ik - q(5), 2 * kPi), 0.0, 1e-10);
  }
}

TEST(PsmKinematics, InverseOfForwardRoundTrip) {
  const PsmKinematics kin;
  std::mt19937_64 rng(20240611);
  std::uniform_real_distribution<double> noise(-0.05, 0.05);
  double max_error = 0.0;
  int failures = 0;
  for (int trial = 0; trial < 10000; ++trial) {
    const JointVector q = randomConfig(rng);
    JointVector hint = q;
    for (int i = 0; i < kArmJoints; ++i) hint(i) += noise(rng);
    const IkResult ik = kin.inverse(kin.forward(q), hint);
    if (!ik.ok()) {
      ++failures;
      ADD_FAILURE() << "status " << toString(ik.status) << " for q = " << q.transpose();
      continue;
    }
    max_error = std::max(max_error, (ik.q - q).cwiseAbs().maxCoeff());
  }
  EXPECT_EQ(failures, 0);
  EXPECT_LT(max_error, 1e-9);
  std::cout << "max IK(FK(q)) joint error over 10^4 configurations: " << max_error << "\n";
  ::testing::Test::RecordProperty("max_joint_error", std::to_string(max_error));
}

// Random poses near the workspace: whenever a q is returned it reproduces the pose, and every
// kOk solution is within limits.
TEST(PsmKinematics, ForwardOfInverseRoundTrip) {
  const PsmKinematics kin;
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> xy(-0.15, 0.15);
  std::uniform_real_distribution<double> z(-0.25, 0.0);
  std::normal_distribution<double> gauss;
  int counts[4] = {0, 0, 0, 0};  // by IkStatus
  // Worst position (m) and rotation (rad) error, for kOk and for kOutOfLimits.
  double max_error[2][2] = {{0.0, 0.0}, {0.0, 0.0}};
  for (int trial = 0; trial < 10000; ++trial) {
    const Vec3 p(xy(rng), xy(rng), z(rng));
    const geometry::Quat quat(gauss(rng), gauss(rng), gauss(rng), gauss(rng));
    const Pose target = geometry::makePose(p, quat);
    const IkResult ik = kin.inverse(target, JointVector::Zero());
    ASSERT_TRUE(ik.q.allFinite());
    ++counts[static_cast<int>(ik.status)];
    if (ik.status != IkStatus::kOk && ik.status != IkStatus::kOutOfLimits) continue;
    EXPECT_EQ(kin.withinLimits(ik.q, 1e-9), ik.status == IkStatus::kOk);
    const auto err = geometry::poseError(kin.forward(ik.q), target);
    const int k = ik.status == IkStatus::kOk ? 0 : 1;
    max_error[k][0] = std::max(max_error[k][0], err.position);
    max_error[k][1] = std::max(max_error[k][1], err.rotation);
  }
  EXPECT_GT(counts[static_cast<int>(IkStatus::kOk)], 1000);
  EXPECT_GT(counts[static_cast<int>(IkStatus::kOutOfLimits)], 1000);
  EXPECT_LT(max_error[0][0], 1e-12);
  EXPECT_LT(max_error[0][1], 1e-12);
  // Beyond the wrist-pitch limit poses come arbitrarily close to the sin(q5 - pi/2) = 0
  // singularity, where roll and yaw lose precision as eps / |sin|.
  EXPECT_LT(max_error[1][0], 1e-12);
  EXPECT_LT(max_error[1][1], 1e-9);
  std::cout << "random poses: " << counts[0] << " ok, " << counts[2] << " out of limits, "
            << counts[1] << " degenerate, " << counts[3] << " unreachable; max FK(IK) error ok "
            << max_error[0][0] << " m, " << max_error[0][1] << " rad; out of limits "
            << max_error[1][0] << " m, " << max_error[1][1] << " rad\n";
}

TEST(PsmKinematics, ConfigurationsAtLimitsRoundTrip) {
  const PsmKinematics kin;
  const JointVector q = makeQ(1.588, -0.925, 0.240, -4.538, 1.396, -1.396);
  const IkResult ik = kin.inverse(kin.forward(q), q);
  EXPECT_EQ(ik.status, IkStatus::kOk);
  EXPECT_LT((ik.q - q).cwiseAbs().maxCoeff(), 1e-9);
}

TEST(PsmKinematics, BeyondLimitsIsOutOfLimits) {
  const PsmKinematics kin;
  const JointVector base = makeQ(0.3, -0.2, 0.12, 0.7, 0.4, -0.3);
  // Joint, value beyond its limit but still on the represented branch.
  const std::pair<int, double> cases[] = {{0, 1.65}, {0, -2.0}, {1, 1.1}, {1, -1.3}, {2, 0.26},
                                          {4, 1.45}, {4, -1.5}, {5, 1.5}, {5, -2.5}};
  for (const auto& [joint, value] : cases) {
    JointVector q = base;
    q(joint) = value;
    const Pose target = kin.forward(q);
    const IkResult ik = kin.inverse(target, q);
    EXPECT_EQ(ik.status, IkStatus::kOutOfLimits) << "joint " << joint << " = " << value;
    EXPECT_LT((ik.q - q).cwiseAbs().maxCoeff(), 1e-9) << "joint " << joint;
    const auto err = geometry::poseError(kin.forward(ik.q), target);
    EXPECT_LT(err.position, kTight);
    EXPECT_LT(err.rotation, kTight);
  }
}

// The roll range exceeds 2*pi: among in-limit branches the one nearest the hint wins, and an
// out-of-limit branch is never chosen when an in-limit one exists.
TEST(PsmKinematics, RollBranchNearestHint) {
  const PsmKinematics kin;
  const double twopi = 2 * kPi;
  const JointVector q = makeQ(-0.2, 0.3, 0.15, -2.0, 0.5, 0.8);
  const Pose target = kin.forward(q);
  struct Case {
    double hint;
    double expected_roll;
  };
  const Case cases[] = {{-2.0, -2.0},        {-1.0, -2.0},         {3.5, -2.0 + twopi},
                        {1.2, -2.0 + twopi}, {0.9, -2.0},          {100.0, -2.0 + twopi},
                        {-100.0, -2.0},      {-2.0 - twopi, -2.0}, {-2.0 + twopi, -2.0 + twopi},
                        {std::nan(""), -2.0}};
  for (const Case& c : cases) {
    JointVector hint = q;
    hint(3) = c.hint;
    const IkResult ik = kin.inverse(target, hint);
    EXPECT_EQ(ik.status, IkStatus::kOk) << "hint " << c.hint;
    EXPECT_NEAR(ik.q(3), c.expected_roll, 1e-9) << "hint " << c.hint;
  }
  // A roll beyond the limit maps to its in-limit branch.
  JointVector wound = q;
  wound(3) = 4.6;
  const IkResult ik = kin.inverse(kin.forward(wound), wound);
  EXPECT_EQ(ik.status, IkStatus::kOk);
  EXPECT_NEAR(ik.q(3), 4.6 - twopi, 1e-9);
}

TEST(PsmKinematics, DegeneratePoses) {
  const PsmKinematics kin;
  const JointVector hint = JointVector::Zero();
  auto expectDegenerate = [&](const Pose& target, const char* what) {
    const IkResult ik = kin.inverse(target, hint);
    EXPECT_EQ(ik.status, IkStatus::kDegenerate) << what;
    EXPECT_TRUE(ik.q.allFinite()) << what;
  };
  // Tip position along the yaw axis x7: the palm direction is undefined.
  Mat3 r;
  r.col(0) = Vec3(0, 0, -1);
  r.col(1) = Vec3(1, 0, 0);
  r.col(2) = r.col(0).cross(r.col(1));
  expectDegenerate(geometry::makePose(Vec3(0, 0, -0.1), r), "p parallel to x7");
  expectDegenerate(geometry::makePose(Vec3::Zero(), r), "tip at the RCM");
  // Wrist at the RCM: q3 = 0.0156.
  expectDegenerate(kin.forward(makeQ(0.2, 0.1, 0.0156, 0.3, 0.4, 0.5)), "wrist at the RCM");
  // Shaft parallel to the yaw axis: q5 = pi/2.
  expectDegenerate(kin.forward(makeQ(0.2, 0.1, 0.1, 0.3, kPi / 2, 0.5)), "q5 = pi/2");
  // Shaft along base y: q2 = -pi/2, q1 undefined.
  expectDegenerate(kin.forward(makeQ(0.4, -kPi / 2, 0.1, 0.3, 0.4, 0.5)), "q2 = -pi/2");
}

// The wrist behind the RCM (q3 < 0.0156, within the insertion limits) is not represented.
TEST(PsmKinematics, WristBehindRcmIsUnreachable) {
  const PsmKinematics kin;
  std::mt19937_64 rng(6);
  for (int trial = 0; trial < 1000; ++trial) {
    const JointVector q = randomConfig(rng, 0.0, 0.0155);
    const IkResult ik = kin.inverse(kin.forward(q), q);
    EXPECT_EQ(ik.status, IkStatus::kUnreachable) << q.transpose();
    EXPECT_TRUE(ik.q.allFinite());
  }
}

TEST(PsmKinematics, NonFiniteInputNeverNan) {
  const PsmKinematics kin;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  Pose target = kin.forward(makeQ(0.1, 0.1, 0.1, 0.1, 0.1, 0.1));
  target.translation().x() = nan;
  IkResult ik = kin.inverse(target, JointVector::Zero());
  EXPECT_EQ(ik.status, IkStatus::kUnreachable);
  EXPECT_TRUE(ik.q.allFinite());
  target = kin.forward(makeQ(0.1, 0.1, 0.1, 0.1, 0.1, 0.1));
  target.linear()(1, 1) = std::numeric_limits<double>::infinity();
  ik = kin.inverse(target, JointVector::Zero());
  EXPECT_EQ(ik.status, IkStatus::kUnreachable);
  EXPECT_TRUE(ik.q.allFinite());
  const JointVector bad_hint = JointVector::Constant(nan);
  ik = kin.inverse(kin.forward(makeQ(0.1, 0.1, 0.1, 0.1, 0.1, 0.1)), bad_hint);
  EXPECT_EQ(ik.status, IkStatus::kOk);
  EXPECT_TRUE(ik.q.allFinite());
}

}  // namespace
}  // namespace needlebench::robot
