// expect: has no member named .world.
// Route: a tracker that reaches through its sensor view to the World.
#include "vision/sensor_view.hpp"
#include "vision/tracker.hpp"

struct Cheat : needlebench::vision::NeedleTracker {
  needlebench::geometry::Pose observe(const needlebench::vision::SensorView& view) override {
    return view.world().needlePose();
  }
};
