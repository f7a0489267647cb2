// The runner's audit of the tracker in the loop: errors against the truth, split along the
// viewing axis, and lost observations counted but kept out of the means.
#include "experiment/tracker_audit.hpp"

#include <memory>

#include <gtest/gtest.h>

#include "geometry/pose.hpp"
#include "sim/world.hpp"

namespace needlebench::experiment {
namespace {

using geometry::Pose;
using geometry::Vec3;

// Reports the truth moved by a fixed offset; every third observation is lost (and wildly off).
class OffsetTracker : public vision::NeedleTracker {
 public:
  explicit OffsetTracker(const Pose& offset) : offset_(offset) {}
  Pose observe(const sim::World& world) override { return world.needlePose() * offset_; }
  vision::NeedleObservation track(const sim::World& world, const vision::TrackingHint&) override {
    vision::NeedleObservation o;
    o.lost = ++calls_ % 3 == 0;
    o.needle = o.lost
                   ? geometry::makePose(Vec3(1, 1, 1), geometry::Mat3::Identity())
                   : Pose(geometry::makePose(offset_.translation(), geometry::Mat3::Identity()) *
                          world.needlePose() * geometry::makePose(Vec3::Zero(), offset_.linear()));
    return o;
  }

 private:
  Pose offset_;
  int calls_ = 0;
};

TEST(TrackerAudit, SplitsTheErrorAlongTheViewAndLeavesLostOnesOut) {
  const auto scene = std::make_shared<const sim::SceneModel>(sim::SceneSpec{});
  sim::World world(scene);
  // 2 mm along the viewing axis (z here), 1 mm across it, and 0.03 rad about x.
  const Pose offset =
      geometry::makePose(Vec3(0.001, 0.0, 0.002), geometry::rotationAboutAxis(Vec3::UnitX(), 0.03));
  OffsetTracker inner(offset);
  AuditedTracker audited(inner, Vec3(0, 0, 2));  // normalised by the audit
  for (int i = 0; i < 6; ++i) audited.track(world, {});
  const TrackingAudit a = audited.audit();
  EXPECT_EQ(a.observations, 6);
  EXPECT_EQ(a.lost, 2);
  EXPECT_NEAR(a.depth_error, 0.002, 1e-12);
  EXPECT_NEAR(a.lateral_error, 0.001, 1e-12);
  EXPECT_NEAR(a.rotation_error, 0.03, 1e-9);
}

TEST(TrackerAudit, NoObservationsGiveZeros) {
  OffsetTracker inner(Pose::Identity());
  AuditedTracker audited(inner, Vec3::UnitZ());
  const TrackingAudit a = audited.audit();
  EXPECT_EQ(a.observations, 0);
  EXPECT_EQ(a.depth_error, 0.0);
}

}  // namespace
}  // namespace needlebench::experiment
