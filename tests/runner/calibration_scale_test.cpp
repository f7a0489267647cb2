// calibration.scale multiplies every sigma of the section: a condition at scale 2 draws the same
// true arms as one with the sigmas written doubled (the same trial seed), and scale 0 none.
#include <gtest/gtest.h>

#include <memory>

#include "description/config.hpp"
#include "runner/trial.hpp"

namespace needlebench::runner {
namespace {

description::ExperimentConfig scaled() {
  return description::parseExperimentText(
      "calibration_scale.yaml",
      "name: calibration_scale\n"
      "trials: 1\n"
      "perturbation: {mode: physical}\n"
      "calibration: {sigma_base_rotation: 0.004, sigma_base_translation: 0.0004,\n"
      "              sigma_joint_offset: [0.002, 0.002, 0.0004, 0.01, 0.01, 0.01]}\n"
      "conditions:\n"
      "  - label: scale 2\n"
      "    calibration: {scale: 2}\n"
      "  - label: written doubled\n"
      "    calibration: {sigma_base_rotation: 0.008, sigma_base_translation: 0.0008,\n"
      "                  sigma_joint_offset: [0.004, 0.004, 0.0008, 0.02, 0.02, 0.02]}\n"
      "  - label: scale 0\n"
      "    calibration: {scale: 0}\n");
}

TEST(CalibrationScale, ScaleTwoDrawsTheArmsOfDoubledSigmasAndZeroNone) {
  const description::ExperimentConfig e = scaled();
  ASSERT_EQ(e.conditions.size(), 3u);
  EXPECT_FALSE(e.conditions[2].calibration.any());
  EXPECT_TRUE(e.conditions[0].calibration.any());
  PhysicsTrialRunner runner;
  const std::uint64_t seed = seedOf(e, 0, 0);
  auto tips = [&](int k) {
    std::unique_ptr<TrialSession> s =
        runner.start(e.conditions[static_cast<std::size_t>(k)], 0, seed);
    EXPECT_TRUE(s->ready());
    std::array<geometry::Pose, sim::kArms> true_T_believed;
    for (int arm = 0; arm < sim::kArms; ++arm) {
      const auto a = static_cast<std::size_t>(arm);
      const geometry::Pose believed =
          s->scene().arms.base[a] * s->scene().arms.kinematics.forward(s->world().armJoints(arm));
      true_T_believed[a] = believed.inverse() * s->world().toolTipPose(arm);
    }
    return true_T_believed;
  };
  const auto scale2 = tips(0), doubled = tips(1), none = tips(2);
  for (std::size_t arm = 0; arm < sim::kArms; ++arm) {
    EXPECT_GT(scale2[arm].translation().norm(), 0.0005) << "arm " << arm;
    EXPECT_TRUE(scale2[arm].isApprox(doubled[arm], 1e-9)) << "arm " << arm;
    EXPECT_LT(none[arm].translation().norm(), 1e-6) << "arm " << arm;
  }
}

}  // namespace
}  // namespace needlebench::runner
