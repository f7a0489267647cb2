#include "uncertainty/tracking_noise.hpp"

#include <random>

#include "util/checks.hpp"

namespace needlebench::uncertainty {

void TrackingNoiseSpec::validate() const {
  util::requireNonNegative(sigma_rotation, "TrackingNoiseSpec.sigma_rotation");
  util::requireNonNegative(sigma_depth, "TrackingNoiseSpec.sigma_depth");
  util::requireNonNegative(sigma_lateral, "TrackingNoiseSpec.sigma_lateral");
}

bool TrackingNoiseSpec::noiseless() const {
  return sigma_rotation == 0.0 && sigma_depth == 0.0 && sigma_lateral == 0.0;
}

geometry::Pose addTrackingNoise(const geometry::Pose& true_world_T_needle,
                                const geometry::Pose& world_T_camera, const TrackingNoiseSpec& spec,
                                util::Rng& rng) {
  spec.validate();
  if (spec.noiseless()) return true_world_T_needle;

  // One distribution object: libstdc++ caches the second normal of each polar-method pair.
  std::normal_distribution<double> normal(0.0, 1.0);
  geometry::Vec3 axis = geometry::Vec3::Zero();
  while (axis.squaredNorm() == 0.0) {
    const double ax = normal(rng);
    const double ay = normal(rng);
    const double az = normal(rng);
    axis = geometry::Vec3(ax, ay, az);
  }
  const double angle = normal(rng);
  const double depth = normal(rng);
  const double lateral_x = normal(rng);
  const double lateral_y = normal(rng);

  geometry::Pose observed = true_world_T_needle;
  // Skipping zero-sigma components keeps them exact rather than perturbed by rounding.
  if (spec.sigma_rotation > 0.0) {
    observed.linear() = geometry::Mat3(
        geometry::rotationAboutAxis(axis, spec.sigma_rotation * angle) * observed.linear());
  }
  const geometry::Mat3 camera = world_T_camera.linear();
  if (spec.sigma_depth > 0.0) {
    const geometry::Vec3 depth_axis = -camera.col(2).normalized();
    observed.translation() += (spec.sigma_depth * depth) * depth_axis;
  }
  if (spec.sigma_lateral > 0.0) {
    observed.translation() += (spec.sigma_lateral * lateral_x) * camera.col(0).normalized() +
                              (spec.sigma_lateral * lateral_y) * camera.col(1).normalized();
  }
  return observed;
}

}  // namespace needlebench::uncertainty
