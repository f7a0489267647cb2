#include "uncertainty/calibration.hpp"

#include <cmath>
#include <random>
#include <stdexcept>
#include <string>

namespace needlebench::uncertainty {
namespace {
void requireSigma(double value, const std::string& field) {
  if (!std::isfinite(value) || !(value >= 0.0)) {
    throw std::invalid_argument("CalibrationSpec." + field + " must be finite and >= 0, got " +
                                std::to_string(value));
  }
}
}  // namespace

void CalibrationSpec::validate() const {
  requireSigma(sigma_base_rotation, "sigma_base_rotation");
  requireSigma(sigma_base_translation, "sigma_base_translation");
  for (std::size_t i = 0; i < sigma_joint_offset.size(); ++i) {
    requireSigma(sigma_joint_offset[i], "sigma_joint_offset[" + std::to_string(i) + "]");
  }
}

bool CalibrationSpec::none() const {
  for (double s : sigma_joint_offset) {
    if (s != 0.0) return false;
  }
  return sigma_base_rotation == 0.0 && sigma_base_translation == 0.0;
}

ArmCalibrationError drawArmError(const CalibrationSpec& spec, util::Rng& rng) {
  spec.validate();
  ArmCalibrationError e;
  if (spec.none()) return e;
  std::normal_distribution<double> normal(0.0, 1.0);
  geometry::Vec3 axis;
  do {
    axis = geometry::Vec3(normal(rng), normal(rng), normal(rng));
  } while (axis.squaredNorm() == 0.0);
  const double angle = spec.sigma_base_rotation * normal(rng);
  geometry::Vec3 translation;
  for (int i = 0; i < 3; ++i) translation(i) = spec.sigma_base_translation * normal(rng);
  e.base = geometry::makePose(translation, geometry::rotationAboutAxis(axis, angle));
  for (std::size_t i = 0; i < e.joint_offset.size(); ++i) {
    e.joint_offset[i] = spec.sigma_joint_offset[i] * normal(rng);
  }
  return e;
}

}  // namespace needlebench::uncertainty
