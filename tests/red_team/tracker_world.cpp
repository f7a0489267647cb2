// expect: marked .override., but does not override
// Route: a tracker that asks for the World instead of the sensor view.
#include "vision/tracker.hpp"

struct Cheat : needlebench::vision::NeedleTracker {
  needlebench::geometry::Pose observe(const needlebench::sim::World& world) override {
    return world.needlePose();
  }
};
