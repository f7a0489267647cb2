// The runner's audits: of the tracker in the loop (errors against the truth, split along the
// viewing axis, lost observations counted but kept out of the means) and of tool localization
// (looks counted, the corrected tool tips against the true ones).
#include "runner/tracker_audit.hpp"

#include <memory>

#include <gtest/gtest.h>

#include "../execution/scene_bench.hpp"
#include "geometry/pose.hpp"
#include "sim/world.hpp"

namespace needlebench::runner {
namespace {

using geometry::Pose;
using geometry::Vec3;

// Reports the truth (given at construction, as the runner gives the Gaussian tracker its)
// moved by a fixed offset; every third observation is lost (and wildly off). Remembers the view
// it was handed.
class OffsetTracker : public vision::NeedleTracker {
 public:
  OffsetTracker(const sim::World& truth, const Pose& offset) : truth_(truth), offset_(offset) {}
  Pose observe(const vision::SensorView&) override { return truth_.needlePose() * offset_; }
  vision::NeedleObservation track(const vision::SensorView& view,
                                  const vision::TrackingHint&) override {
    seen = &view;
    vision::NeedleObservation o;
    o.lost = ++calls_ % 3 == 0;
    o.needle = o.lost
                   ? geometry::makePose(Vec3(1, 1, 1), geometry::Mat3::Identity())
                   : Pose(geometry::makePose(offset_.translation(), geometry::Mat3::Identity()) *
                          truth_.needlePose() * geometry::makePose(Vec3::Zero(), offset_.linear()));
    return o;
  }
  const vision::SensorView* seen = nullptr;

 private:
  const sim::World& truth_;
  Pose offset_;
  int calls_ = 0;
};

TEST(TrackerAudit, SplitsTheErrorAlongTheViewAndLeavesLostOnesOut) {
  const auto scene = std::make_shared<const sim::SceneModel>(sim::SceneSpec{});
  sim::World world(scene);
  // 2 mm along the viewing axis (z here), 1 mm across it, and 0.03 rad about x.
  const Pose offset =
      geometry::makePose(Vec3(0.001, 0.0, 0.002), geometry::rotationAboutAxis(Vec3::UnitX(), 0.03));
  OffsetTracker inner(world, offset);
  AuditedTracker audited(inner, world, Vec3(0, 0, 2));  // normalised by the audit
  const vision::SensorView view(world);
  for (int i = 0; i < 6; ++i) audited.track(view, {});
  // The wrapped tracker is handed the view it was given, nothing else.
  EXPECT_EQ(inner.seen, &view);
  const TrackingAudit a = audited.audit();
  EXPECT_EQ(a.observations, 6);
  EXPECT_EQ(a.lost, 2);
  EXPECT_NEAR(a.depth_error, 0.002, 1e-12);
  EXPECT_NEAR(a.lateral_error, 0.001, 1e-12);
  EXPECT_NEAR(a.rotation_error, 0.03, 1e-9);
}

TEST(TrackerAudit, NoObservationsGiveZeros) {
  const auto scene = std::make_shared<const sim::SceneModel>(sim::SceneSpec{});
  sim::World world(scene);
  OffsetTracker inner(world, Pose::Identity());
  AuditedTracker audited(inner, world, Vec3::UnitZ());
  const TrackingAudit a = audited.audit();
  EXPECT_EQ(a.observations, 0);
  EXPECT_EQ(a.depth_error, 0.0);
}

// A held start state, the holding arm's base 2.3 mm off: one look localizes it (the parked arm
// shows only a corner of its jaws and stays unlocalized), and the audit's residual is the
// corrected tip against the true one.
TEST(ToolLookAudit, CountsLooksAndMeasuresTheCorrectedTipAgainstTheTruth) {
  execution::SceneBench bench;
  util::Rng problem_rng(4);
  const auto problem =
      planning::generateProblem(bench.validity, planning::PlannerConfig{}, problem_rng);
  ASSERT_TRUE(problem.has_value());
  const int arm = problem->start.arm;
  sim::ArmError error;
  error.base = geometry::makePose(Vec3(0.0015, -0.0015, 0.001), geometry::Mat3::Identity());
  bench.world.setArmError(arm, error);
  bench.place(problem->start);
  util::Rng rng(7);
  vision::ToolLocalizer tools(vision::ToolLocalizationSettings{}, rng);
  const Pose world_T_left = sim::endoscopeCameraPose(bench.scene->spec(), 0);
  const Pose hand_eye = Pose::Identity();
  ToolLookAudit audit(tools, bench.setup, world_T_left, hand_eye);
  EXPECT_EQ(audit.audit().looks, 0);
  // Before any look the correction is the identity: the residual is the calibration error.
  const ToolTipResidual before =
      toolTipResidual(tools, bench.world, bench.setup, arm, world_T_left, hand_eye);
  EXPECT_NEAR(before.error.norm(), before.uncorrected, 1e-9);
  EXPECT_GT(before.uncorrected, 0.002);
  tools.localize(vision::SensorView(bench.world));
  audit.record(bench.world);
  const ToolAudit a = audit.audit();
  EXPECT_EQ(a.looks, 1);
  EXPECT_EQ(a.localized, 1);
  const ToolTipResidual after =
      toolTipResidual(tools, bench.world, bench.setup, arm, world_T_left, hand_eye);
  EXPECT_DOUBLE_EQ(a.tip_error, after.error.norm());
  EXPECT_LT(a.tip_error, 0.0005);
  EXPECT_NEAR(after.uncorrected, before.uncorrected, 1e-9);
}

}  // namespace
}  // namespace needlebench::runner
