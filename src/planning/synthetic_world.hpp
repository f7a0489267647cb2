// A cheap, analytic stand-in for the MuJoCo/IK world, for testing and benchmarking the planner
// without a simulator. Geometry is in metres, centred on the workspace cube.
#pragma once

#include "geometry/pose.hpp"
#include "planning/hybrid_state.hpp"

namespace needlebench::planning {

struct SyntheticWorldConfig {
  int grasps = 10;  // arm 0 holds grasps [0, grasps / 2), arm 1 the rest
  geometry::Vec3 centre{0.0, 0.0, 0.0};
  double half_extent = 0.03;  // the needle stays in this cube
  // Arm 0 reaches needle x < centre.x + reach_overlap, arm 1 x > centre.x - reach_overlap.
  double reach_overlap = 0.01;
  double max_tilt = 1.2;  // rad between the needle's z axis and world +z
  // A wall |y - centre.y| < wall_half_thickness the needle passes only where
  // |z - centre.z| < window_half_height; thickness 0 removes it.
  double wall_half_thickness = 0.002;
  double window_half_height = 0.008;
  // Handoffs only where y > centre.y + handoff_min_y and, with parity_rule, between grasps of
  // different index parity (standing in for "grasp points far enough apart"); the parity rule
  // makes half the (arm, grasp) pairs unreachable from any start.
  double handoff_min_y = 0.01;
  bool parity_rule = true;
  // Transfers are checked at poses this far apart.
  double transfer_step = 0.001;          // m
  double transfer_rotation_step = 0.05;  // rad
};

class SyntheticWorld : public HybridValidity {
 public:
  explicit SyntheticWorld(const SyntheticWorldConfig& config) : config_(config) {}
  bool stateValid(const HybridState& s) const override;
  bool transferValid(const HybridState& from, const geometry::Pose& to) const override;
  bool handoffValid(const HybridState& from, int arm, int grasp) const override;
  int graspCount() const override { return config_.grasps; }

  // Calls so far, to see what the planner spends.
  long stateChecks() const { return state_checks_; }
  long transferChecks() const { return transfer_checks_; }
  long handoffChecks() const { return handoff_checks_; }

 private:
  bool poseValid(const geometry::Pose& needle, int arm, int grasp) const;

  SyntheticWorldConfig config_;
  mutable long state_checks_ = 0;
  mutable long transfer_checks_ = 0;
  mutable long handoff_checks_ = 0;
};

}  // namespace needlebench::planning
