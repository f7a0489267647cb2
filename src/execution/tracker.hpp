// The needle tracker the executors observe the needle through (the paper's UpdateNeedlePose).
#pragma once

#include "geometry/pose.hpp"
#include "sim/world.hpp"
#include "uncertainty/tracking_noise.hpp"
#include "util/seed.hpp"

namespace needlebench::execution {

class NeedleTracker {
 public:
  virtual ~NeedleTracker() = default;
  // The reported world_T_needle. Never changes the simulated needle.
  virtual geometry::Pose observe(const sim::World& world) = 0;
};

// Truth from the simulation plus noise redrawn at each observation, expressed along the axes of
// the endoscope camera (depth = its viewing axis).
class NoisyTracker : public NeedleTracker {
 public:
  NoisyTracker(const uncertainty::TrackingNoiseSpec& noise, const geometry::Pose& world_T_camera,
               util::Rng& rng);
  geometry::Pose observe(const sim::World& world) override;

 private:
  uncertainty::TrackingNoiseSpec noise_;
  geometry::Pose camera_;
  util::Rng& rng_;
};

}  // namespace needlebench::execution
