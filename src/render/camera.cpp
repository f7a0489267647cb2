#include "render/camera.hpp"

#include <cmath>

#include "util/error.hpp"

namespace needlebench::render {
namespace {
constexpr double kPi = 3.14159265358979323846;
}  // namespace

std::string cameraNames(const mjModel* m) {
  std::string names;
  for (int i = 0; i < m->ncam; ++i) {
    if (i > 0) names += ", ";
    const char* name = mj_id2name(m, mjOBJ_CAMERA, i);
    names += name != nullptr ? name : "#" + std::to_string(i);
  }
  return names.empty() ? "none" : names;
}

int cameraId(const mjModel* m, const std::string& name) {
  const int id = mj_name2id(m, mjOBJ_CAMERA, name.c_str());
  if (id < 0) {
    throw util::InputError("unknown camera '" + name + "' (cameras: " + cameraNames(m) + ")");
  }
  return id;
}

PinholeCamera PinholeCamera::fromMujoco(const mjModel* m, const mjData* d, int camera_id, int width,
                                        int height) {
  if (camera_id < 0 || camera_id >= m->ncam) {
    throw util::InputError("camera id " + std::to_string(camera_id) + " out of range (model has " +
                           std::to_string(m->ncam) + " cameras)");
  }
  PinholeCamera cam;
  const mjtNum* pos = d->cam_xpos + 3 * camera_id;
  cam.world_T_camera.translation() = geometry::Vec3(pos[0], pos[1], pos[2]);
  cam.world_T_camera.linear() =
      Eigen::Map<const Eigen::Matrix<mjtNum, 3, 3, Eigen::RowMajor>>(d->cam_xmat + 9 * camera_id);
  cam.fovy_rad = m->cam_fovy[camera_id] * kPi / 180.0;
  cam.width = width;
  cam.height = height;
  return cam;
}

double PinholeCamera::focalPixels() const {
  return 0.5 * static_cast<double>(height) / std::tan(0.5 * fovy_rad);
}

double PinholeCamera::depth(const geometry::Vec3& world_point) const {
  return -(world_T_camera.inverse() * world_point).z();
}

std::optional<Eigen::Vector2d> PinholeCamera::project(const geometry::Vec3& world_point) const {
  const geometry::Vec3 local = world_T_camera.inverse() * world_point;
  const double z = -local.z();
  if (!(z > 0.0)) return std::nullopt;
  const double f = focalPixels();
  // Image y points up in the camera frame but rows run down.
  return Eigen::Vector2d(0.5 * width + f * local.x() / z, 0.5 * height - f * local.y() / z);
}

bool PinholeCamera::inImage(const Eigen::Vector2d& pixel) const {
  return pixel.x() >= 0.0 && pixel.y() >= 0.0 && pixel.x() < width && pixel.y() < height;
}

}  // namespace needlebench::render
