#include "vision/instrument_mask.hpp"

#include <algorithm>
#include <cmath>

#include <opencv2/imgproc.hpp>

namespace needlebench::vision {
namespace {

bool isOnOrBeyond(const mjModel* m, int body, int ancestor) {
  for (int b = body; b > 0; b = m->body_parentid[b]) {
    if (b == ancestor) return true;
  }
  return false;
}

// Half extents of the geom's bounding box in its own frame.
geometry::Vec3 halfExtents(const mjModel* m, int g) {
  const mjtNum* s = m->geom_size + 3 * g;
  switch (m->geom_type[g]) {
    case mjGEOM_BOX:
    case mjGEOM_ELLIPSOID:
      return {s[0], s[1], s[2]};
    case mjGEOM_CAPSULE:
      return {s[0], s[0], s[1] + s[0]};
    case mjGEOM_CYLINDER:
      return {s[0], s[0], s[1]};
    case mjGEOM_SPHERE:
      return {s[0], s[0], s[0]};
    default: {
      const double r = m->geom_rbound[g];
      return {r, r, r};
    }
  }
}

}  // namespace

std::vector<int> distalInstrumentGeoms(const mjModel* m, const sim::SceneIndex& index) {
  std::vector<int> geoms;
  for (const sim::ArmIndex& arm : index.arm) {
    if (arm.yaw_body < 0) continue;
    const int wrist = m->body_parentid[arm.yaw_body];
    for (const int g : arm.geoms) {
      if (isOnOrBeyond(m, m->geom_bodyid[g], wrist)) geoms.push_back(g);
    }
  }
  return geoms;
}

ArmReadings readArms(const sim::World& world) {
  ArmReadings r;
  for (int arm = 0; arm < sim::kArms; ++arm) {
    r.q[static_cast<std::size_t>(arm)] = world.armJoints(arm);
    r.jaw[static_cast<std::size_t>(arm)] = world.jawAngle(arm);
  }
  return r;
}

void poseBelievedArms(const mjModel* nominal, mjData* d, const sim::SceneIndex& index,
                      const ArmReadings& readings) {
  for (int arm = 0; arm < sim::kArms; ++arm) {
    const auto k = static_cast<std::size_t>(arm);
    const sim::ArmIndex& a = index.arm[k];
    for (int i = 0; i < robot::kArmJoints; ++i) {
      d->qpos[a.qpos[static_cast<std::size_t>(i)]] = readings.q[k](i);
    }
    for (const int jaw : a.jaw_qpos) d->qpos[jaw] = 0.5 * readings.jaw[k];
  }
  mj_kinematics(nominal, d);
}

BelievedArms::BelievedArms(const mjModel* nominal) : model_(mj_copyModel(nullptr, nominal)) {
  // mj_kinematics needs no constraint rows, contacts or stack: without them the data is ~0.1 ms
  // to make instead of ~0.5 s (the scene's njmax 3000 sizes dense njmax x njmax arrays).
  model_->njmax = 1;
  model_->nconmax = 1;
  model_->nstack = 1000;
  data_ = mj_makeData(model_);
}

BelievedArms::~BelievedArms() {
  mj_deleteData(data_);
  mj_deleteModel(model_);
}

void BelievedArms::pose(const sim::SceneIndex& index, const ArmReadings& readings) {
  poseBelievedArms(model_, data_, index, readings);
}

cv::Mat instrumentMask(const mjModel* m, const mjData* d, const std::vector<int>& geoms,
                       const render::PinholeCamera& camera, int grow_px) {
  cv::Mat mask = cv::Mat::zeros(camera.height, camera.width, CV_8U);
  const double f = camera.focalPixels();
  const auto pixel = [](const Eigen::Vector2d& uv) {
    return cv::Point(cvRound(uv.x()), cvRound(uv.y()));
  };
  std::vector<cv::Point> corners, hull;
  for (const int g : geoms) {
    const geometry::Vec3 centre(d->geom_xpos[3 * g], d->geom_xpos[3 * g + 1],
                                d->geom_xpos[3 * g + 2]);
    const Eigen::Map<const Eigen::Matrix<mjtNum, 3, 3, Eigen::RowMajor>> axes(d->geom_xmat + 9 * g);
    const mjtNum* size = m->geom_size + 3 * g;
    const int type = m->geom_type[g];
    if (type == mjGEOM_SPHERE || type == mjGEOM_CAPSULE) {
      // Round shapes as discs and a thick segment: their silhouettes, not their boxes'.
      const double half = type == mjGEOM_CAPSULE ? size[1] : 0.0;
      const geometry::Vec3 a = centre - half * axes.col(2);
      const geometry::Vec3 b = centre + half * axes.col(2);
      const auto pa = camera.project(a);
      const auto pb = camera.project(b);
      if (!pa || !pb) continue;
      const double depth = std::min(camera.depth(a), camera.depth(b));
      const int radius = static_cast<int>(std::ceil(f * size[0] / depth)) + grow_px;
      cv::line(mask, pixel(*pa), pixel(*pb), cv::Scalar(255), 2 * radius + 1, cv::LINE_8);
      continue;
    }
    const geometry::Vec3 half = halfExtents(m, g);
    corners.clear();
    bool in_front = true;
    for (int k = 0; k < 8 && in_front; ++k) {
      const geometry::Vec3 local((k & 1 ? 1 : -1) * half.x(), (k & 2 ? 1 : -1) * half.y(),
                                 (k & 4 ? 1 : -1) * half.z());
      const auto uv = camera.project(centre + axes * local);
      in_front = uv.has_value();
      if (in_front) corners.push_back(pixel(*uv));
    }
    if (!in_front) continue;
    cv::convexHull(corners, hull);
    cv::fillConvexPoly(mask, hull, cv::Scalar(255), cv::LINE_8);
    if (grow_px > 0) {
      cv::polylines(mask, hull, true, cv::Scalar(255), 2 * grow_px + 1, cv::LINE_8);
    }
  }
  return mask;
}

}  // namespace needlebench::vision
