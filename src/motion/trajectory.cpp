#include "motion/trajectory.hpp"

#include <algorithm>
#include <cmath>

namespace needlebench::motion {

robot::JointVector JointTrajectory::at(double t, robot::JointVector* qdot) const {
  if (qdot) qdot->setZero();
  if (q.empty()) return robot::JointVector::Zero();
  if (t <= 0.0 || q.size() == 1) return q.front();
  if (t >= time.back()) return q.back();
  const auto it = std::upper_bound(time.begin(), time.end(), t);
  const std::size_t i = static_cast<std::size_t>(it - time.begin()) - 1;
  const double span = time[i + 1] - time[i];
  const double s = span > 0.0 ? (t - time[i]) / span : 1.0;
  if (qdot && span > 0.0) *qdot = (q[i + 1] - q[i]) / span;
  return q[i] + s * (q[i + 1] - q[i]);
}

JointTrajectory timeCartesianPath(int arm, std::vector<robot::JointVector> q,
                                  const robot::PsmKinematics& kin, const MotionLimits& limits) {
  JointTrajectory traj;
  traj.arm = arm;
  traj.time.push_back(0.0);
  for (std::size_t i = 1; i < q.size(); ++i) {
    const auto err = geometry::poseError(kin.forward(q[i - 1]), kin.forward(q[i]));
    const double dt =
        std::max({err.position / limits.linear_speed, err.rotation / limits.angular_speed, 1e-4});
    traj.time.push_back(traj.time.back() + dt);
  }
  traj.q = std::move(q);
  return traj;
}

JointTrajectory timeJointMove(int arm, const robot::JointVector& from, const robot::JointVector& to,
                              const MotionLimits& limits) {
  const robot::JointVector delta = to - from;
  double duration = 1e-3;
  for (int i = 0; i < robot::kArmJoints; ++i) {
    const double speed = i < 2    ? limits.outer_joint_speed
                         : i == 2 ? limits.insertion_speed
                                  : limits.wrist_joint_speed;
    duration = std::max(duration, std::abs(delta(i)) / speed);
  }
  // Waypoints every ~10 ms keep the interpolation joint-linear and the feed-forward smooth.
  const int n = std::max(1, static_cast<int>(std::ceil(duration / 0.01)));
  JointTrajectory traj;
  traj.arm = arm;
  for (int k = 0; k <= n; ++k) {
    const double s = static_cast<double>(k) / n;
    traj.q.push_back(from + s * delta);
    traj.time.push_back(s * duration);
  }
  return traj;
}

JointTrajectory concatenate(JointTrajectory first, const JointTrajectory& then) {
  if (first.empty()) return then;
  const double t0 = first.duration();
  for (std::size_t k = 1; k < then.q.size(); ++k) {
    first.q.push_back(then.q[k]);
    first.time.push_back(t0 + then.time[k]);
  }
  return first;
}

bool execute(sim::World& world, const JointTrajectory& trajectory, const MotionLimits& limits,
             const StepMonitor& monitor) {
  if (trajectory.empty()) return true;
  const double dt = world.timestep();
  const int steps = static_cast<int>(std::ceil((trajectory.duration() + limits.settle_time) / dt));
  for (int k = 1; k <= steps; ++k) {
    robot::JointVector qdot;
    const robot::JointVector q = trajectory.at(k * dt, &qdot);
    world.setServoTarget(trajectory.arm, q, qdot);
    world.step();
    if (monitor && !monitor(world)) return false;
  }
  return true;
}

}  // namespace needlebench::motion
