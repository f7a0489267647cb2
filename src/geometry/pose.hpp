// Rigid poses as Eigen value types, and the few operations on them the testbench needs.
#pragma once

#include <Eigen/Geometry>

namespace needlebench::geometry {

// A rigid transform. Composition reads right to left: world_T_tool = world_T_base * base_T_tool.
using Pose = Eigen::Isometry3d;
using Vec3 = Eigen::Vector3d;
using Mat3 = Eigen::Matrix3d;
using Quat = Eigen::Quaterniond;

Pose makePose(const Vec3& position, const Quat& rotation);
Pose makePose(const Vec3& position, const Mat3& rotation);

// MuJoCo stores positions as 3 doubles and quaternions as (w, x, y, z).
Pose poseFromMujoco(const double* pos, const double* quat_wxyz);
void poseToMujoco(const Pose& pose, double* pos, double* quat_wxyz);

Mat3 rotationAboutAxis(const Vec3& axis, double angle);  // axis need not be unit length
// Rotation angle in [0, pi] of a rotation matrix.
double rotationAngle(const Mat3& rotation);

// Distance between two poses: translation in metres, rotation angle in radians.
struct PoseError {
  double position = 0.0;
  double rotation = 0.0;
};
PoseError poseError(const Pose& a, const Pose& b);

// Position interpolated linearly, orientation by slerp; t in [0, 1].
Pose interpolate(const Pose& from, const Pose& to, double t);

// A pose rotated by `angle` about the world axis through `point` with direction `axis`.
Pose rotateAboutWorldAxis(const Pose& pose, const Vec3& point, const Vec3& axis, double angle);

}  // namespace needlebench::geometry
