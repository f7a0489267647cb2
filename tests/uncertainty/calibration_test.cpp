// Calibration error draws: nothing drawn when every sigma is 0, the same generator state gives
// the same error, and the drawn spreads match the sigmas (fixed seed, 4-sigma bands).
#include "uncertainty/calibration.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

namespace needlebench::uncertainty {
namespace {

TEST(Calibration, NoneConsumesNoDrawsAndIsTheIdentity) {
  util::Rng a(5), b(5);
  const ArmCalibrationError e = drawArmError(CalibrationSpec{}, a);
  EXPECT_TRUE(e.base.isApprox(geometry::Pose::Identity(), 0.0));
  for (double o : e.joint_offset) EXPECT_EQ(o, 0.0);
  EXPECT_EQ(a(), b());
}

TEST(Calibration, SameStateSameErrorAndZeroSigmasContributeNothing) {
  CalibrationSpec spec;
  spec.sigma_base_rotation = 0.01;
  spec.sigma_joint_offset[2] = 0.001;
  util::Rng a(9), b(9);
  const ArmCalibrationError x = drawArmError(spec, a), y = drawArmError(spec, b);
  EXPECT_TRUE(x.base.isApprox(y.base, 0.0));
  EXPECT_EQ(x.joint_offset, y.joint_offset);
  EXPECT_EQ(x.base.translation().norm(), 0.0);  // sigma_base_translation is 0
  EXPECT_EQ(x.joint_offset[0], 0.0);
  EXPECT_NE(x.joint_offset[2], 0.0);
}

TEST(Calibration, SpreadsMatchTheSigmas) {
  CalibrationSpec spec;
  spec.sigma_base_rotation = 0.02;
  spec.sigma_base_translation = 0.001;
  spec.sigma_joint_offset = {0.01, 0.01, 0.002, 0.03, 0.03, 0.03};
  util::Rng rng(2020);
  const int n = 4000;
  double angle2 = 0, trans2 = 0, insertion2 = 0;
  for (int i = 0; i < n; ++i) {
    const ArmCalibrationError e = drawArmError(spec, rng);
    angle2 += std::pow(geometry::rotationAngle(e.base.linear()), 2);
    trans2 += e.base.translation().squaredNorm() / 3.0;
    insertion2 += e.joint_offset[2] * e.joint_offset[2];
  }
  const double band = 4.0 / std::sqrt(2.0 * n);  // sd of s/sigma
  EXPECT_NEAR(std::sqrt(angle2 / n) / 0.02, 1.0, band);
  EXPECT_NEAR(std::sqrt(trans2 / n) / 0.001, 1.0, band / std::sqrt(3.0));
  EXPECT_NEAR(std::sqrt(insertion2 / n) / 0.002, 1.0, band);
}

TEST(Calibration, RejectsNegativeOrNonFiniteSigmas) {
  CalibrationSpec spec;
  spec.sigma_joint_offset[4] = -1.0;
  util::Rng rng(1);
  EXPECT_THROW(drawArmError(spec, rng), std::invalid_argument);
  spec.sigma_joint_offset[4] = 0.0;
  spec.sigma_base_rotation = std::nan("");
  EXPECT_THROW(drawArmError(spec, rng), std::invalid_argument);
}

}  // namespace
}  // namespace needlebench::uncertainty
