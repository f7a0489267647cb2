#include "geometry/pose.hpp"

#include <algorithm>
#include <cmath>

namespace needlebench::geometry {

Pose makePose(const Vec3& position, const Quat& rotation) {
  return makePose(position, rotation.normalized().toRotationMatrix());
}

Pose makePose(const Vec3& position, const Mat3& rotation) {
  Pose pose = Pose::Identity();
  pose.linear() = rotation;
  pose.translation() = position;
  return pose;
}

Pose poseFromMujoco(const double* pos, const double* quat_wxyz) {
  return makePose(Vec3(pos[0], pos[1], pos[2]),
                  Quat(quat_wxyz[0], quat_wxyz[1], quat_wxyz[2], quat_wxyz[3]));
}

void poseToMujoco(const Pose& pose, double* pos, double* quat_wxyz) {
  const Vec3 p = pose.translation();
  const Quat q(pose.linear());
  pos[0] = p.x();
  pos[1] = p.y();
  pos[2] = p.z();
  quat_wxyz[0] = q.w();
  quat_wxyz[1] = q.x();
  quat_wxyz[2] = q.y();
  quat_wxyz[3] = q.z();
}

Mat3 rotationAboutAxis(const Vec3& axis, double angle) {
  return Eigen::AngleAxisd(angle, axis.normalized()).toRotationMatrix();
}

double rotationAngle(const Mat3& rotation) {
  // atan2 of sine and cosine parts stays accurate near 0 and pi, unlike acos of the trace.
  const double cos_part = std::clamp((rotation.trace() - 1.0) / 2.0, -1.0, 1.0);
  const Vec3 skew(rotation(2, 1) - rotation(1, 2), rotation(0, 2) - rotation(2, 0),
                  rotation(1, 0) - rotation(0, 1));
  return std::atan2(0.5 * skew.norm(), cos_part);
}

PoseError poseError(const Pose& a, const Pose& b) {
  return {(a.translation() - b.translation()).norm(),
          rotationAngle(a.linear().transpose() * b.linear())};
}

Pose interpolate(const Pose& from, const Pose& to, double t) {
  const Quat qa(from.linear());
  const Quat qb(to.linear());
  return makePose((1.0 - t) * from.translation() + t * to.translation(), qa.slerp(t, qb));
}

Pose rotateAboutWorldAxis(const Pose& pose, const Vec3& point, const Vec3& axis, double angle) {
  const Mat3 r = rotationAboutAxis(axis, angle);
  return makePose(point + r * (pose.translation() - point), Mat3(r * pose.linear()));
}

}  // namespace needlebench::geometry
