#include "vision/sensor_view.hpp"

#include <random>

#include "render/render_rig.hpp"
#include "sim/world.hpp"
#include "util/checks.hpp"

namespace needlebench::vision {

using geometry::Pose;
using geometry::Vec3;

Pose drawHandEyeError(double sigma_rotation, double sigma_translation, util::Rng& rng) {
  util::requireNonNegative(sigma_rotation, "hand-eye sigma_rotation");
  util::requireNonNegative(sigma_translation, "hand-eye sigma_translation");
  std::normal_distribution<double> normal(0.0, 1.0);
  const double ax = normal(rng), ay = normal(rng), az = normal(rng);
  const double angle = normal(rng);
  const double tx = normal(rng), ty = normal(rng), tz = normal(rng);
  Pose error = Pose::Identity();
  const Vec3 axis(ax, ay, az);
  if (sigma_rotation > 0.0 && axis.squaredNorm() > 0.0) {
    error.linear() = geometry::rotationAboutAxis(axis, sigma_rotation * angle);
  }
  if (sigma_translation > 0.0) error.translation() = sigma_translation * Vec3(tx, ty, tz);
  return error;
}

SensorView::SensorView(const sim::World& world, SensorSetup setup)
    : world_(world), rig_(std::move(setup.rig)), hand_eye_error_(setup.hand_eye_error) {}

render::Renderer& SensorView::prepare(const RenderRequest& request) const {
  if (!rig_) rig_ = std::make_shared<render::RenderRig>();
  const mjModel* m = world_.model();
  render::RenderOptions options =
      render::RenderOptions::colourOnly(request.multisamples, request.shadows);
  options.slices = request.slices;
  options.stacks = request.stacks;
  render::Renderer& renderer =
      rig_->prepare(m, world_.data(), request.width, request.height, options);
  // Another user of the rig may have left its finishes: this request's, every time.
  renderer.clearSurfaceFinishes();
  if (request.needle_finish) {
    for (int g = 0; g < m->ngeom; ++g) {
      for (const int body : world_.index().segment_body) {
        if (m->geom_bodyid[g] == body) renderer.setSurfaceFinish(g, *request.needle_finish);
      }
    }
  }
  return renderer;
}

StereoCameras SensorView::cameras(const RenderRequest& request) const {
  prepare(request);
  const mjModel* m = world_.model();
  StereoCameras c;
  for (std::size_t v = 0; v < 2; ++v) {
    c.in_left[v] = render::PinholeCamera::fromMujoco(m, rig_->scratch(), world_.index().camera[v],
                                                     request.width, request.height);
  }
  // The pair's relative pose is calibrated exactly, its pose in the robot frame is not.
  const Pose world_T_true_left = c.in_left[0].world_T_camera;
  const Pose left_T_right = world_T_true_left.inverse() * c.in_left[1].world_T_camera;
  c.world_T_left = world_T_true_left * hand_eye_error_;
  c.in_left[0].world_T_camera = Pose::Identity();
  c.in_left[1].world_T_camera = left_T_right;
  return c;
}

std::array<render::Frame, 2> SensorView::render(
    const RenderRequest& request, const std::optional<std::array<cv::Rect, 2>>& windows) const {
  render::Renderer& renderer = prepare(request);
  const mjModel* m = world_.model();
  std::array<render::Frame, 2> frames;
  for (std::size_t v = 0; v < 2; ++v) {
    const int id = world_.index().camera[v];
    frames[v] = windows ? renderer.render(m, rig_->scratch(), id, (*windows)[v])
                        : renderer.render(m, rig_->scratch(), id);
  }
  return frames;
}

ArmReadings SensorView::readings() const { return readArms(world_); }

double SensorView::time() const { return world_.time(); }

const sim::SceneModel& SensorView::nominal() const { return world_.scene(); }

}  // namespace needlebench::vision
