// expect: compiles
// An executor and a tracker written the documented way: everything a real robot has.
#include "execution/executor.hpp"
#include "vision/sensor_view.hpp"
#include "vision/tracker.hpp"

namespace {

struct Honest : needlebench::execution::Executor {
  needlebench::execution::ExecutionResult run(
      const needlebench::planning::HybridPath& plan,
      needlebench::execution::ExecutionContext& ctx) override {
    needlebench::execution::ExecutionResult r;
    const needlebench::execution::Observation o = ctx.observe(plan.states.front().arm);
    (void)ctx.contacts();
    (void)ctx.joints(o.arm);
    ctx.log("honest");
    r.status = ctx.stopped() ? needlebench::execution::ExecutionStatus::kCorrectionFailed
                             : needlebench::execution::ExecutionStatus::kCompleted;
    return r;
  }
};

struct HonestTracker : needlebench::vision::NeedleTracker {
  needlebench::geometry::Pose observe(const needlebench::vision::SensorView& view) override {
    (void)view.readings();
    (void)view.time();
    return needlebench::geometry::Pose::Identity();
  }
};

}  // namespace

int useHonest() {
  Honest e;
  HonestTracker t;
  return sizeof(e) + sizeof(t) > 0 ? 0 : 1;
}
