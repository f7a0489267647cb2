#include "uncertainty/perturbation.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <iostream>
#include <limits>
#include <stdexcept>
#include <string>

#include "geometry/needle_arc.hpp"
#include "geometry/pose.hpp"

namespace needlebench::uncertainty {
namespace {

using geometry::Mat3;
using geometry::Pose;
using geometry::Vec3;

constexpr int kDraws = 10000;

// A needle away from the origin and not axis-aligned, so frame mix-ups show.
Pose needlePose() {
  return geometry::makePose(Vec3(0.03, -0.02, 0.11),
                            geometry::rotationAboutAxis(Vec3(0.3, -1.0, 0.5), 0.9));
}

Pose graspFrame(const Pose& world_T_needle) {
  return world_T_needle * geometry::arcFrame(geometry::NeedleShape{}, 0.7);
}

PerturbationSpec paperSpec(double magnitude) {
  PerturbationSpec spec;
  spec.enabled = true;
  spec.magnitude = magnitude;
  return spec;
}

// 4-sigma binomial band around n*p.
void expectBinomial(int count, int n, double p, const char* what) {
  const double mean = n * p;
  const double sd = std::sqrt(n * p * (1.0 - p));
  EXPECT_LE(std::abs(count - mean), 4.0 * sd) << what << ": " << count << " of " << n;
}

void expectRejected(const PerturbationSpec& spec, const std::string& field) {
  try {
    spec.validate();
    ADD_FAILURE() << "accepted a bad " << field;
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
  }
}

struct Tally {
  int normal = 0;
  int radial = 0;
  int tangent = 0;
  int positive = 0;
  double sum_abs = 0.0;
  double sum_abs_sq = 0.0;
  double min_abs = 1e9;
  double max_abs = -1e9;
};

Tally drawMany(const PerturbationSpec& spec, std::uint64_t seed, const AxisMask& mask = kAllAxes) {
  util::Rng rng(seed);
  const Pose frame = graspFrame(needlePose());
  Tally t;
  for (int i = 0; i < kDraws; ++i) {
    const Perturbation p = drawPerturbation(spec, frame, rng, mask);
    switch (p.axis) {
      case PerturbationAxis::kNormal:
        ++t.normal;
        EXPECT_TRUE(p.world_axis.isApprox(frame.linear().col(2), 1e-15));
        break;
      case PerturbationAxis::kRadial:
        ++t.radial;
        EXPECT_TRUE(p.world_axis.isApprox(frame.linear().col(1), 1e-15));
        break;
      case PerturbationAxis::kTangent:
        ++t.tangent;
        EXPECT_TRUE(p.world_axis.isApprox(frame.linear().col(0), 1e-15));
        break;
    }
    EXPECT_TRUE(p.point.isApprox(frame.translation(), 1e-15));
    const double a = std::abs(p.angle);
    t.positive += p.angle > 0.0 ? 1 : 0;
    t.sum_abs += a;
    t.sum_abs_sq += a * a;
    t.min_abs = std::min(t.min_abs, a);
    t.max_abs = std::max(t.max_abs, a);
  }
  return t;
}

TEST(Perturbation, AxisFrequenciesMatchPaper) {
  const Tally t = drawMany(paperSpec(0.2), 20240601);
  EXPECT_EQ(t.normal + t.radial + t.tangent, kDraws);
  expectBinomial(t.normal, kDraws, 0.5, "normal");
  expectBinomial(t.radial, kDraws, 0.25, "radial");
  expectBinomial(t.tangent, kDraws, 0.25, "tangent");
#ifdef __GLIBCXX__
  // Regression pin for this seed; the distributions are libstdc++'s.
  EXPECT_EQ(t.normal, 5003);
  EXPECT_EQ(t.radial, 2501);
  EXPECT_EQ(t.tangent, 2496);
#endif
}

TEST(Perturbation, AngleIsThetaPlusJitterWithRandomSign) {
  const double theta = 0.3;
  const double j = 0.01;
  const Tally t = drawMany(paperSpec(theta), 77);
  EXPECT_GE(t.min_abs, theta - j);
  EXPECT_LE(t.max_abs, theta + j);
  // The jitter really spans its range.
  EXPECT_LT(t.min_abs, theta - 0.99 * j);
  EXPECT_GT(t.max_abs, theta + 0.99 * j);
  expectBinomial(t.positive, kDraws, 0.5, "positive sign");
  // U(-j, j) has sd j/sqrt(3); 4-sigma band on the mean, and its variance.
  const double mean = t.sum_abs / kDraws;
  const double var = t.sum_abs_sq / kDraws - mean * mean;
  EXPECT_NEAR(mean, theta, 4.0 * j / std::sqrt(3.0 * kDraws));
  EXPECT_NEAR(var, j * j / 3.0, 0.05 * j * j / 3.0);
#ifdef __GLIBCXX__
  EXPECT_EQ(t.positive, 4936);
#endif
  std::cout << "[ measured ] |angle| in [" << t.min_abs << ", " << t.max_abs
            << "], mean - theta = " << mean - theta << ", var/(j^2/3) = " << var / (j * j / 3.0)
            << ", positive = " << t.positive << "\n";
}

TEST(Perturbation, ApplyKeepsGraspPointAndRotatesByDrawnAngle) {
  const Pose needle = needlePose();
  const Pose needle_T_grasp = geometry::arcFrame(geometry::NeedleShape{}, 0.7);
  const Pose frame = needle * needle_T_grasp;
  util::Rng rng(5);
  for (int i = 0; i < 200; ++i) {
    const Perturbation p = drawPerturbation(paperSpec(0.2 + 0.01 * (i % 30)), frame, rng);
    const Pose moved = applyPerturbation(needle, p);
    // P, and every other point of the rotation axis, stays put.
    EXPECT_LT(((moved * needle_T_grasp).translation() - frame.translation()).norm(), 1e-12);
    const Vec3 on_axis = needle.inverse() * (p.point + 0.02 * p.world_axis);
    EXPECT_LT((moved * on_axis - (p.point + 0.02 * p.world_axis)).norm(), 1e-12);

    const Mat3 delta = moved.linear() * needle.linear().transpose();
    EXPECT_NEAR(geometry::rotationAngle(delta), std::abs(p.angle), 1e-12);
    // Signed angle about the drawn axis: the rotation vector is angle * axis.
    const Eigen::AngleAxisd measured(delta);
    EXPECT_LT((measured.angle() * measured.axis() - p.angle * p.world_axis).norm(), 1e-12);
    EXPECT_NEAR(geometry::poseError(needle, moved).rotation, std::abs(p.angle), 1e-12);
  }
}

TEST(Perturbation, SameSeedSameDraws) {
  const Pose frame = graspFrame(needlePose());
  const PerturbationSpec spec = paperSpec(0.4);
  util::Rng a(123);
  util::Rng b(123);
  util::Rng c(124);
  int differ = 0;
  for (int i = 0; i < 1000; ++i) {
    const Perturbation pa = drawPerturbation(spec, frame, a);
    const Perturbation pb = drawPerturbation(spec, frame, b);
    const Perturbation pc = drawPerturbation(spec, frame, c);
    EXPECT_EQ(pa.axis, pb.axis);
    EXPECT_EQ(pa.angle, pb.angle);  // bitwise
    EXPECT_EQ(pa.world_axis, pb.world_axis);
    differ += pa.angle != pc.angle ? 1 : 0;
  }
  EXPECT_EQ(a, b);
  EXPECT_GT(differ, 990);
}

TEST(Perturbation, DisabledIsIdentityAndDrawsNothing) {
  const Pose needle = needlePose();
  PerturbationSpec spec = paperSpec(0.2);
  spec.enabled = false;
  util::Rng rng(9);
  const util::Rng before = rng;
  const Perturbation p = drawPerturbation(spec, graspFrame(needle), rng);
  EXPECT_EQ(rng, before);
  EXPECT_EQ(p.angle, 0.0);
  EXPECT_EQ(applyPerturbation(needle, p).matrix(), needle.matrix());
}

TEST(Perturbation, ZeroJitterGivesExactMagnitude) {
  PerturbationSpec spec = paperSpec(0.25);
  spec.jitter = 0.0;
  util::Rng rng(3);
  for (int i = 0; i < 100; ++i) {
    EXPECT_EQ(std::abs(drawPerturbation(spec, graspFrame(needlePose()), rng).angle), 0.25);
  }
}

TEST(Perturbation, CustomProbabilitiesAreHonoured) {
  PerturbationSpec spec = paperSpec(0.2);
  spec.p_normal = 0.0;
  spec.p_radial = 0.0;
  spec.p_tangent = 1.0;
  const Tally t = drawMany(spec, 11);
  EXPECT_EQ(t.tangent, kDraws);

  spec.p_normal = 0.2;
  spec.p_radial = 0.7;
  spec.p_tangent = 0.1;
  const Tally u = drawMany(spec, 12);
  expectBinomial(u.normal, kDraws, 0.2, "normal");
  expectBinomial(u.radial, kDraws, 0.7, "radial");
  expectBinomial(u.tangent, kDraws, 0.1, "tangent");
}

TEST(Perturbation, ValidateRejectsBadSpecs) {
  EXPECT_NO_THROW(PerturbationSpec{}.validate());
  EXPECT_NO_THROW(paperSpec(0.5).validate());

  PerturbationSpec s = paperSpec(0.2);
  s.magnitude = -0.1;
  expectRejected(s, "magnitude");
  s.magnitude = std::nan("");
  expectRejected(s, "magnitude");
  s.magnitude = std::numeric_limits<double>::infinity();
  expectRejected(s, "magnitude");

  s = paperSpec(0.2);
  s.jitter = -0.01;
  expectRejected(s, "jitter");

  s = paperSpec(0.2);
  s.p_normal = -0.5;
  s.p_radial = 0.75;
  s.p_tangent = 0.75;
  expectRejected(s, "p_normal");
  s = paperSpec(0.2);
  s.p_radial = std::nan("");
  expectRejected(s, "p_radial");
  s = paperSpec(0.2);
  s.p_tangent = -0.25;
  s.p_normal = 1.0;
  expectRejected(s, "p_tangent");
  s = paperSpec(0.2);
  s.p_tangent = 0.3;  // sums to 1.05
  expectRejected(s, "sum to 1");
  s.p_tangent = 0.25 + 1e-10;  // within tolerance
  EXPECT_NO_THROW(s.validate());

  // The draw validates too, whether or not the spec is enabled.
  util::Rng rng(1);
  s.p_tangent = 0.5;
  EXPECT_THROW(drawPerturbation(s, graspFrame(needlePose()), rng), std::invalid_argument);
  s.enabled = false;
  EXPECT_THROW(drawPerturbation(s, graspFrame(needlePose()), rng), std::invalid_argument);
}

// Hold contact: the axis is drawn among the held ones with the paper's weights renormalised over
// them (R_p and T_p held: 1/2 each; Z_p and T_p: 2/3 and 1/3), never an unheld one.
TEST(Perturbation, MaskedAxesAreDrawnWithRenormalisedWeights) {
  const Tally radial_tangent = drawMany(paperSpec(0.2), 20240601, {false, true, true});
  EXPECT_EQ(radial_tangent.normal, 0);
  EXPECT_EQ(radial_tangent.radial + radial_tangent.tangent, kDraws);
  expectBinomial(radial_tangent.radial, kDraws, 0.5, "radial of R_p, T_p");
  const Tally normal_tangent = drawMany(paperSpec(0.2), 20240602, {true, false, true});
  EXPECT_EQ(normal_tangent.radial, 0);
  EXPECT_EQ(normal_tangent.normal + normal_tangent.tangent, kDraws);
  expectBinomial(normal_tangent.normal, kDraws, 2.0 / 3.0, "normal of Z_p, T_p");
  // The angle is the full theta +- jitter whatever the mask.
  EXPECT_GE(radial_tangent.min_abs, 0.19);
  EXPECT_LE(radial_tangent.max_abs, 0.21);
  std::cout << "[ measured ] R_p/T_p " << radial_tangent.radial << '/' << radial_tangent.tangent
            << ", Z_p/T_p " << normal_tangent.normal << '/' << normal_tangent.tangent << "\n";
#ifdef __GLIBCXX__
  EXPECT_EQ(radial_tangent.radial, 5003);
  EXPECT_EQ(normal_tangent.normal, 6597);
#endif
}

// The mask changes which axis a draw lands on, not how many numbers it takes: the same seed
// leaves the generator in the same state, so a trial's later draws do not depend on the rolls.
TEST(Perturbation, MaskDoesNotChangeTheDrawCount) {
  util::Rng a(5), b(5);
  const Pose frame = graspFrame(needlePose());
  for (int i = 0; i < 100; ++i) {
    const Perturbation pa = drawPerturbation(paperSpec(0.2), frame, a);
    const Perturbation pb = drawPerturbation(paperSpec(0.2), frame, b, {false, true, true});
    EXPECT_EQ(pa.angle, pb.angle);  // same sign and jitter draws
    EXPECT_NE(pb.axis, PerturbationAxis::kNormal);
  }
  EXPECT_EQ(a(), b());
}

TEST(Perturbation, NoHeldAxisWithWeightDrawsNothing) {
  PerturbationSpec spec = paperSpec(0.2);
  spec.p_normal = 0.5;
  spec.p_radial = 0.5;
  spec.p_tangent = 0.0;
  util::Rng rng(3), fresh(3);
  const Perturbation p =
      drawPerturbation(spec, graspFrame(needlePose()), rng, {false, false, true});
  EXPECT_TRUE(p.none_held);
  EXPECT_EQ(p.angle, 0.0);
  EXPECT_EQ(rng(), fresh());
}

// The rule: an axis within 30 deg of the pad plane is held. The pad normal and the axis across
// the wire (out_of_plane) turn with the grasp's roll about T_p: at roll 0 out_of_plane is Z_p.
TEST(Perturbation, HeldAxesFollowTheRoll) {
  const Pose frame = graspFrame(needlePose());
  const Vec3 r = frame.linear().col(1), z = frame.linear().col(2);
  auto across = [&](double roll_deg) {
    const double a = roll_deg * 3.14159265358979323846 / 180.0;
    return Vec3(std::cos(a) * z + std::sin(a) * r);
  };
  EXPECT_EQ(heldAxes(frame, across(0)), (AxisMask{false, true, true}));
  EXPECT_EQ(heldAxes(frame, across(180)), (AxisMask{false, true, true}));
  EXPECT_EQ(heldAxes(frame, across(90)), (AxisMask{true, false, true}));
  EXPECT_EQ(heldAxes(frame, across(270)), (AxisMask{true, false, true}));
  EXPECT_EQ(heldAxes(frame, across(45)), (AxisMask{false, false, true}));
  EXPECT_EQ(heldAxes(frame, across(25)), (AxisMask{false, true, true}));   // R_p 25 deg out
  EXPECT_EQ(heldAxes(frame, across(65)), (AxisMask{true, false, true}));   // Z_p 25 deg out
  EXPECT_EQ(heldAxes(frame, across(35)), (AxisMask{false, false, true}));  // R_p 35 deg out
  // A grasp a few mrad off its nominal roll keeps its axes.
  EXPECT_EQ(heldAxes(frame, across(0.3)), (AxisMask{false, true, true}));
}

TEST(Perturbation, AxisNames) {
  EXPECT_STREQ(toString(PerturbationAxis::kNormal), "normal");
  EXPECT_STREQ(toString(PerturbationAxis::kRadial), "radial");
  EXPECT_STREQ(toString(PerturbationAxis::kTangent), "tangent");
  EXPECT_STREQ(toString(PerturbationHold::kContact), "contact");
  EXPECT_STREQ(toString(PerturbationHold::kAttach), "attach");
}

}  // namespace
}  // namespace needlebench::uncertainty
