#include "vision/tracker.hpp"

#include <algorithm>

namespace needlebench::vision {

NeedleObservation NeedleTracker::track(const SensorView& view, const TrackingHint& /*hint*/) {
  NeedleObservation o;
  o.needle = observe(view);
  return o;
}

NoisyTracker::NoisyTracker(const uncertainty::TrackingNoiseSpec& noise,
                           const geometry::Pose& world_T_camera, util::Rng& rng,
                           const sim::World& truth)
    : truth_(truth), noise_(noise), camera_(world_T_camera), rng_(rng) {
  noise_.validate();
}

NeedleObservation NoisyTracker::track(const SensorView& view, const TrackingHint& /*hint*/) {
  NeedleObservation o;
  o.needle = observe(view);
  o.sigma_position = std::max(noise_.sigma_depth, noise_.sigma_lateral);
  o.sigma_rotation = noise_.sigma_rotation;
  return o;
}

geometry::Pose NoisyTracker::observe(const SensorView& /*view*/) {
  return uncertainty::addTrackingNoise(truth_.needlePose(), camera_, noise_, rng_);
}

}  // namespace needlebench::vision
