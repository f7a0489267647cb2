#include "vision/tracker.hpp"

#include <algorithm>

namespace needlebench::vision {

NeedleObservation NeedleTracker::track(const sim::World& world, const TrackingHint& /*hint*/) {
  NeedleObservation o;
  o.needle = observe(world);
  return o;
}

NoisyTracker::NoisyTracker(const uncertainty::TrackingNoiseSpec& noise,
                           const geometry::Pose& world_T_camera, util::Rng& rng)
    : noise_(noise), camera_(world_T_camera), rng_(rng) {
  noise_.validate();
}

NeedleObservation NoisyTracker::track(const sim::World& world, const TrackingHint& /*hint*/) {
  NeedleObservation o;
  o.needle = observe(world);
  o.sigma_position = std::max(noise_.sigma_depth, noise_.sigma_lateral);
  o.sigma_rotation = noise_.sigma_rotation;
  return o;
}

geometry::Pose NoisyTracker::observe(const sim::World& world) {
  return uncertainty::addTrackingNoise(world.needlePose(), camera_, noise_, rng_);
}

}  // namespace needlebench::vision
