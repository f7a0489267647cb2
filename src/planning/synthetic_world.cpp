#include "planning/synthetic_world.hpp"

#include <algorithm>
#include <cmath>

namespace needlebench::planning {

bool SyntheticWorld::poseValid(const geometry::Pose& needle, int arm, int grasp) const {
  const int split = config_.grasps / 2;
  if (grasp < 0 || grasp >= config_.grasps || (arm == 0) != (grasp < split)) {
    return false;
  }
  const geometry::Vec3 d = needle.translation() - config_.centre;
  if (d.cwiseAbs().maxCoeff() > config_.half_extent) {
    return false;
  }
  if (arm == 0 ? d.x() >= config_.reach_overlap : d.x() <= -config_.reach_overlap) {
    return false;
  }
  if (needle.linear()(2, 2) < std::cos(config_.max_tilt)) {
    return false;
  }
  return !(std::abs(d.y()) < config_.wall_half_thickness &&
           std::abs(d.z()) >= config_.window_half_height);
}

bool SyntheticWorld::stateValid(const HybridState& s) const {
  ++state_checks_;
  return poseValid(s.needle, s.arm, s.grasp);
}

bool SyntheticWorld::transferValid(const HybridState& from, const geometry::Pose& to) const {
  ++transfer_checks_;
  const geometry::PoseError e = geometry::poseError(from.needle, to);
  const int steps = std::max(
      1, static_cast<int>(std::ceil(std::max(e.position / config_.transfer_step,
                                             e.rotation / config_.transfer_rotation_step))));
  for (int k = 1; k <= steps; ++k) {
    const geometry::Pose pose =
        k == steps ? to : geometry::interpolate(from.needle, to, static_cast<double>(k) / steps);
    if (!poseValid(pose, from.arm, from.grasp)) {
      return false;
    }
  }
  return true;
}

bool SyntheticWorld::handoffValid(const HybridState& from, int arm, int grasp) const {
  ++handoff_checks_;
  if (arm == from.arm ||
      from.needle.translation().y() <= config_.centre.y() + config_.handoff_min_y) {
    return false;
  }
  if (config_.parity_rule && (from.grasp % 2) == (grasp % 2)) {
    return false;
  }
  return poseValid(from.needle, arm, grasp);
}

}  // namespace needlebench::planning
