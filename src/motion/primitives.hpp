// The two motion primitives of the paper as joint trajectories: object-transfer (a Cartesian
// straight line of the needle, held rigidly by one arm) and object-handoff (the receiving arm
// approaches with open jaws from a pre-grasp offset and closes; the giving arm opens, retreats
// and parks). Each planning function checks IK, joint limits, IK continuity and collisions
// before anything moves and says why it cannot run.
#pragma once

#include <array>
#include <optional>
#include <string>
#include <vector>

#include "grasp/grasp_set.hpp"
#include "motion/scene_checker.hpp"
#include "motion/trajectory.hpp"
#include "robot/psm_kinematics.hpp"
#include "sim/scene.hpp"

namespace needlebench::motion {

// Read-only description of the arms for motion planning.
struct ArmSetup {
  std::array<geometry::Pose, sim::kArms> base;  // world_T_rcm
  robot::PsmKinematics kinematics;
  std::array<robot::JointVector, sim::kArms> park;  // where the free arm waits
  double pregrasp_offset = 0.01;                    // m, approach and retreat along the jaw axis
  double max_joint_jump = 0.2;  // rad (m for insertion) between IK waypoints: continuity
  double min_insertion = 0.03;  // m, keeps the wrist well ahead of the RCM
  double jaw_open = 0.6;        // rad, jaws while approaching
  MotionLimits limits;
};
ArmSetup makeArmSetup(const sim::SceneSpec& spec, MotionLimits limits = MotionLimits());

enum class MotionFailure { kNone, kUnreachable, kJointLimits, kDiscontinuous, kCollision };
const char* toString(MotionFailure f);

struct MotionPlan {
  MotionFailure failure = MotionFailure::kNone;
  std::string detail;
  JointTrajectory trajectory;
  bool ok() const { return failure == MotionFailure::kNone; }
};

// In which order a motion's samples are collision-checked. Both orders give the same verdict
// and the same trajectory; they differ only in which collision a failure names when more than
// one sample collides, and in how soon a colliding motion is rejected.
enum class CheckOrder {
  // First sample to last: a failure names the first collision along the motion (what an
  // executor reports).
  kAlongThePath,
  // The end first, then the midpoint, then the quarters and so on (OMPL's
  // DiscreteMotionValidator): a colliding motion is rejected after a few checks. For yes/no
  // questions (the planner's validity), where the failure's name is not used.
  kCoarseToFine,
};

// How to check a moving arm: the rest of the scene, and whether the needle rides on the
// moving frame (transfer) or stays where `scene.needle` says (approach, retreat).
struct CheckContext {
  SceneChecker* checker = nullptr;  // null: no collision checks
  SceneConfiguration scene;
  bool needle_follows_frame = false;
  CheckOrder order = CheckOrder::kAlongThePath;
};

// The samples 1..n of a motion in `order`: 1, 2, ..., n along the path; n, n/2, n/4, 3n/4, ...
// coarse to fine (each index once).
std::vector<int> sampleOrder(int n, CheckOrder order);

// IK of a world tip pose for `arm`, with the setup's insertion floor. Failure as a value.
robot::IkResult solveTip(const ArmSetup& setup, int arm, const geometry::Pose& world_tip,
                         const robot::JointVector& hint);

// Moves a frame rigidly attached to `arm`'s tip (tip_T_frame) along a straight line from
// frame_from to frame_to (position lerp, orientation slerp). `q_start` must put the frame at
// frame_from (it is the first waypoint).
MotionPlan planCartesian(const ArmSetup& setup, int arm, const robot::JointVector& q_start,
                         const geometry::Pose& frame_from, const geometry::Pose& frame_to,
                         const geometry::Pose& tip_T_frame, CheckContext context,
                         double step_scale = 1.0);

// Straight joint-space move, collision-checked at samples along the way.
MotionPlan planJointMove(const ArmSetup& setup, int arm, const robot::JointVector& from,
                         const robot::JointVector& to, CheckContext context);

// Everything a handoff at a fixed needle pose needs, planned before anything moves.
struct HandoffPlan {
  MotionFailure failure = MotionFailure::kNone;
  std::string detail;
  JointTrajectory to_pregrasp;  // receiving arm: current -> pre-grasp (jaws open)
  JointTrajectory approach;     // receiving arm: pre-grasp -> grasp
  JointTrajectory retreat;      // giving arm: grasp -> backed off along its jaws
  JointTrajectory to_park;      // giving arm: backed off -> park
  // What it was planned for: the needle's world pose and the receiving grasp (the receiving
  // tip's target is needle * needle_T_tip).
  geometry::Pose needle = geometry::Pose::Identity();
  geometry::Pose needle_T_tip = geometry::Pose::Identity();
  bool ok() const { return failure == MotionFailure::kNone; }
};

// receiving arm takes the needle at world pose `needle` with tip pose needle * needle_T_tip;
// the giving arm, at q_giving, holds it and releases after the closure.
HandoffPlan planHandoff(const ArmSetup& setup, int receiving, const robot::JointVector& q_receiving,
                        const robot::JointVector& q_giving, const geometry::Pose& needle,
                        const geometry::Pose& needle_T_tip, SceneChecker* checker,
                        CheckOrder order = CheckOrder::kAlongThePath);

// The approach of `plan` planned again from where the receiving arm is now (q_now, at or near
// the pre-grasp) through `setup`, e.g. kinematics corrected by a tool localization made there:
// a straight move to the pre-grasp pose of plan.needle * plan.needle_T_tip, then the straight
// approach along the jaws, with the giving arm at q_giving. Replaces plan.approach and returns
// true when both legs are plannable; otherwise leaves the plan as it was and says why in `why`.
bool replanApproach(const ArmSetup& setup, int receiving, const robot::JointVector& q_now,
                    const robot::JointVector& q_giving, SceneChecker* checker, HandoffPlan& plan,
                    std::string* why = nullptr);

// Only the release half of a handoff (Algorithm 2's GenerateNewReleasePath): the giving arm
// backs off from its current configuration and parks, with the other arm at q_other.
HandoffPlan planRelease(const ArmSetup& setup, int giving, const robot::JointVector& q_giving,
                        const robot::JointVector& q_other, const geometry::Pose& needle,
                        SceneChecker* checker);

}  // namespace needlebench::motion
