// Calibration and kinematic error of a da Vinci arm (design card: dVRK kinematic error). The
// planner and executors work with the nominal kinematics; the physics moves the true arm, whose
// base (camera-robot registration) is off by a small rigid transform and whose joint readings
// are off by fixed offsets (potentiometer offsets, cable stretch).
//
// Draws: for each arm, in this order, three standard normals (rotation axis, normalised), one
// (rotation angle), three (translation), six (joint offsets), from one std::normal_distribution,
// whatever the sigmas; a sigma of 0 contributes exactly nothing. A spec with every sigma 0
// consumes no draws and returns the identity.
#pragma once

#include <array>

#include "geometry/pose.hpp"
#include "util/seed.hpp"

namespace needlebench::uncertainty {

struct CalibrationSpec {
  double sigma_base_rotation = 0.0;            // rad: Gaussian angle about a random axis
  double sigma_base_translation = 0.0;         // m: Gaussian, each axis
  std::array<double, 6> sigma_joint_offset{};  // rad (insertion: m), per joint
  // Throws std::invalid_argument naming the offending field: every sigma finite and >= 0.
  void validate() const;
  bool none() const;
};

struct ArmCalibrationError {
  geometry::Pose base = geometry::Pose::Identity();  // world_T_rcm_true = nominal * base
  std::array<double, 6> joint_offset{};              // true joint = reading + offset
};

ArmCalibrationError drawArmError(const CalibrationSpec& spec, util::Rng& rng);

}  // namespace needlebench::uncertainty
