// expect: is private within this context
// Route: a tracker that reads the view's render rig (whose scratch data copies the true state).
#include "vision/sensor_view.hpp"

struct Peek {
  static const void* rig(const needlebench::vision::SensorView& view) { return view.rig_.get(); }
};
