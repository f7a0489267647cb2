// A presentable configuration of the scene for frame dumps and figures: the needle near the
// workspace centre, tilted toward the endoscope, PSM1 holding it near its tip end and PSM2
// approaching its base end with open jaws, as just before a handoff.
#pragma once

#include <array>

#include "geometry/pose.hpp"
#include "robot/psm_kinematics.hpp"
#include "sim/world.hpp"

namespace needlebench::render {

struct PresentationPose {
  geometry::Pose needle = geometry::Pose::Identity();  // world_T_needle
  std::array<robot::JointVector, sim::kArms> q{};
  std::array<double, sim::kArms> jaw{};
  // Whether the arm's joints came from IK around the needle or are the hand-picked fallback
  // (IK failed, e.g. for a needle moved out of reach).
  std::array<bool, sim::kArms> from_ik{};
};

// The default needle pose: arc centred on the workspace centre, needle plane tilted 30 degrees
// about world x so that it faces the endoscope.
geometry::Pose defaultNeedlePose(const sim::SceneSpec& spec);

// Arm joints that place the tool tips at the needle given as world_T_needle (see file comment).
PresentationPose presentationPose(const sim::World& world, const geometry::Pose& needle);

// Writes the pose into the world (teleport, straight needle) and calls forward().
void applyPresentationPose(sim::World& world, const PresentationPose& pose);

}  // namespace needlebench::render
