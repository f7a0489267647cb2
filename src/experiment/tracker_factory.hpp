// The needle tracker a condition's `tracker:` section asks for.
//
// trial.cpp, per trial, where it builds the NoisyTracker today (after the start state is placed,
// in the worker's thread):
//   util::Rng tracker_rng = util::makeStream(seed, "tracker");
//   const std::unique_ptr<execution::NeedleTracker> tracker =
//       makeTracker(c.tracker, s.scene->spec(), tracker_rng, render_rig_);
// with `std::shared_ptr<render::RenderRig> render_rig_ = std::make_shared<...>()` a member of
// PhysicsTrialRunner (one per worker thread).
//   execution::ExecutionContext ctx{..., *tracker, ...};
// and segments.cpp's observe() goes through execution::observeWithRetries with
// retryPolicyFor(c.tracker, world.timestep()).
#pragma once

#include <memory>

#include "execution/observation.hpp"
#include "execution/stereo_tracker.hpp"
#include "execution/tracker.hpp"
#include "experiment/config.hpp"
#include "render/render_rig.hpp"
#include "sim/scene.hpp"
#include "util/seed.hpp"

namespace needlebench::experiment {

// gaussian: execution::NoisyTracker along endo_left's axes (what trials use today); stereo:
// execution::StereoTracker, rendering through `rig` when given (the worker's, so that its GL
// context is made once per worker rather than once per trial; ~0.5 s), else its own. The
// tracker keeps a reference to `rng`, which must outlive it.
std::unique_ptr<execution::NeedleTracker> makeTracker(
    const TrackerConfig& config, const sim::SceneSpec& scene, util::Rng& rng,
    std::shared_ptr<render::RenderRig> rig = nullptr);

// The stereo tracker's settings from the configuration (the rest at their defaults).
execution::StereoTrackerSettings stereoTrackerSettingsFor(const TrackerConfig& config);

// Lost-track handling: `retries` re-observations, `retry_wait` seconds apart (in steps of
// `timestep`). The Gaussian tracker is never lost, so for it this never waits.
execution::RetryPolicy retryPolicyFor(const TrackerConfig& config, double timestep);

}  // namespace needlebench::experiment
