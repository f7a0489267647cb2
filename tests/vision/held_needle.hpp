// A held start state from the problem generator (seed chosen for a needle ~85 % in view; the
// scene draws its point blue), and the prior an executor would have after a 0.2 rad
// perturbation about the grasp point: the common ground of the image trackers' tests.
#pragma once

#include <gtest/gtest.h>

#include "../execution/scene_bench.hpp"
#include "geometry/needle_arc.hpp"
#include "vision/sensor_view.hpp"
#include "vision/tracker.hpp"

namespace needlebench::vision {

struct HeldNeedle {
  execution::SceneBench bench;
  planning::HybridState state;
  geometry::Pose truth = geometry::Pose::Identity();
  geometry::Pose prior = geometry::Pose::Identity();

  explicit HeldNeedle(std::uint64_t seed = kSeed, const sim::SceneSpec& spec = {}) : bench(spec) {
    util::Rng r(seed);
    const auto problem = planning::generateProblem(bench.validity, planning::PlannerConfig{}, r);
    EXPECT_TRUE(problem.has_value());
    state = problem->start;
    bench.place(state);
    truth = bench.world.needlePose();
    prior = geometry::rotateAboutWorldAxis(truth, graspPoint().translation(),
                                           graspPoint().linear().col(2), 0.2);
  }
  // The grasp frame on the needle (world).
  geometry::Pose graspPoint() const {
    return bench.world.needlePose() *
           geometry::arcFrame(bench.grasps.shape(), bench.grasps[state.grasp].arc_angle);
  }
  // The holding tool tip as the robot believes it: joint readings, nominal kinematics and base.
  geometry::Pose believedTip() const {
    return bench.setup.base[static_cast<std::size_t>(state.arm)] *
           bench.setup.kinematics.forward(bench.world.armJoints(state.arm));
  }
  TrackingHint hint() const {
    TrackingHint h;
    h.prior = prior;
    h.holding_arm = state.arm;
    return h;
  }
  // What ExecutionContext::observe hands a tracker: the holding arm's believed tip as well.
  TrackingHint heldHint() const {
    TrackingHint h = hint();
    h.holding_tip = believedTip();
    return h;
  }
  // The bench's world as a tracker sees it, with the hand-eye error drawn from `rng` first, as
  // a trial's runner draws it before making an image tracker on the same stream.
  SensorView view(util::Rng& rng, double sigma_rotation = 0.0, double sigma_translation = 0.0,
                  std::shared_ptr<render::RenderRig> rig = nullptr) const {
    return SensorView(bench.world,
                      {std::move(rig), drawHandEyeError(sigma_rotation, sigma_translation, rng)});
  }
  static constexpr std::uint64_t kSeed = 4;
};

}  // namespace needlebench::vision
