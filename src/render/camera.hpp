// Pinhole model of a MuJoCo fixed camera, matching what mjr_render draws: the projection uses the
// camera's fovy (vertical), square pixels, and the image centre as principal point. Used to find
// where a world point lands in a rendered frame (tests, the needle tracker).
#pragma once

#include <optional>
#include <string>

#include <mujoco/mujoco.h>
#include <Eigen/Core>

#include "geometry/pose.hpp"

namespace needlebench::render {

// Camera id by name; throws util::InputError "unknown camera 'X' (cameras: a, b, ...)".
int cameraId(const mjModel* m, const std::string& name);
// Comma-separated list of the model's camera names, for error messages.
std::string cameraNames(const mjModel* m);

struct PinholeCamera {
  // World pose in MuJoCo's convention: x right, y up in the image, the camera looks along -z.
  geometry::Pose world_T_camera = geometry::Pose::Identity();
  double fovy_rad = 0.0;  // full vertical field of view
  int width = 0;
  int height = 0;

  // From the model's camera `camera_id` after mj_forward/mj_kinematics (reads cam_xpos, cam_xmat).
  static PinholeCamera fromMujoco(const mjModel* m, const mjData* d, int camera_id, int width,
                                  int height);

  // Focal length in pixels (the same horizontally and vertically).
  double focalPixels() const;
  // Distance of a world point in front of the camera along its optical axis (m); negative behind.
  double depth(const geometry::Vec3& world_point) const;
  // Pixel coordinates (u right, v down, origin at the top-left corner of the image, so pixel
  // (col, row) covers [col, col+1) x [row, row+1)). Empty when the point is not in front of the
  // camera. The result may lie outside the image; see inImage.
  std::optional<Eigen::Vector2d> project(const geometry::Vec3& world_point) const;
  bool inImage(const Eigen::Vector2d& pixel) const;
};

}  // namespace needlebench::render
