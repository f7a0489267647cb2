// Timed joint-space trajectories of one arm, and their execution by the servo in the physics.
#pragma once

#include <functional>
#include <vector>

#include "robot/psm_kinematics.hpp"
#include "sim/world.hpp"

namespace needlebench::motion {

// Speeds the executors move at: within the dVRK PSM's joint velocity limits (about 1 rad/s for
// the outer joints, 0.2 m/s insertion, 8 rad/s for the wrist, as dVRK automation code uses).
// Twice the first slice's Cartesian speeds, with outcomes measured to agree (issue 11's levers).
struct MotionLimits {
  double linear_speed = 0.04;  // m/s of the tool tip (or of the needle during transfers)
  double angular_speed = 1.0;  // rad/s of the tool tip
  // Joint-space moves (approach from and return to park): outer yaw/pitch (rad/s), insertion
  // (m/s), wrist roll/pitch/yaw (rad/s). The dVRK wrist is fast; the outer joints are not.
  double outer_joint_speed = 1.0;
  double insertion_speed = 0.16;
  double wrist_joint_speed = 3.0;
  double settle_time = 0.01;      // s held at the end of each trajectory (10 servo periods)
  double cartesian_step = 0.001;  // m between IK waypoints of Cartesian paths
  double rotation_step = 0.02;    // rad between IK waypoints of Cartesian paths
};

struct JointTrajectory {
  int arm = 0;
  std::vector<robot::JointVector> q;  // waypoints
  std::vector<double> time;           // s, time[0] = 0, increasing
  double duration() const { return time.empty() ? 0.0 : time.back(); }
  bool empty() const { return q.empty(); }
  // Linear interpolation; qdot is the segment's velocity (zero after the end).
  robot::JointVector at(double t, robot::JointVector* qdot = nullptr) const;
};

// Times waypoints so that neither the tip's linear nor its angular speed exceeds the limits.
JointTrajectory timeCartesianPath(int arm, std::vector<robot::JointVector> q,
                                  const robot::PsmKinematics& kin, const MotionLimits& limits);
// Times a straight joint-space move under the joint speed limits.
JointTrajectory timeJointMove(int arm, const robot::JointVector& from, const robot::JointVector& to,
                              const MotionLimits& limits);

// `first` then `then` (which starts where `first` ends: its first waypoint is dropped), as one
// trajectory of `first`'s arm.
JointTrajectory concatenate(JointTrajectory first, const JointTrajectory& then);

// Called after every physics step; returning false stops the execution early.
using StepMonitor = std::function<bool(const sim::World&)>;

// Follows the trajectory with the servo (velocity feed-forward), then holds for settle_time.
// Returns false when the monitor stopped it.
bool execute(sim::World& world, const JointTrajectory& trajectory, const MotionLimits& limits,
             const StepMonitor& monitor = {});

}  // namespace needlebench::motion
