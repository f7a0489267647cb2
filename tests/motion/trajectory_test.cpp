// Joint trajectories: concatenation keeps the waypoints and shifts the second part's times.
#include <gtest/gtest.h>

#include "motion/trajectory.hpp"

namespace needlebench::motion {
namespace {

JointTrajectory line(double from, double to, double duration) {
  JointTrajectory t;
  t.arm = 1;
  for (int k = 0; k <= 4; ++k) {
    t.q.push_back(robot::JointVector::Constant(from + (to - from) * k / 4.0));
    t.time.push_back(duration * k / 4.0);
  }
  return t;
}

TEST(Trajectory, ConcatenateJoinsAtTheSharedWaypoint) {
  const JointTrajectory a = line(0.0, 1.0, 2.0), b = line(1.0, 3.0, 1.0);
  const JointTrajectory c = concatenate(a, b);
  EXPECT_EQ(c.arm, 1);
  ASSERT_EQ(c.q.size(), 9u);  // b's first waypoint is a's last
  EXPECT_DOUBLE_EQ(c.duration(), 3.0);
  EXPECT_DOUBLE_EQ(c.at(1.0)(0), 0.5);
  EXPECT_DOUBLE_EQ(c.at(2.5)(0), 2.0);
  EXPECT_DOUBLE_EQ(c.q.back()(0), 3.0);
  for (std::size_t k = 1; k < c.time.size(); ++k) EXPECT_GT(c.time[k], c.time[k - 1]);
  EXPECT_EQ(concatenate(JointTrajectory{}, b).q.size(), b.q.size());
  EXPECT_EQ(concatenate(a, JointTrajectory{}).q.size(), a.q.size());
}

}  // namespace
}  // namespace needlebench::motion
