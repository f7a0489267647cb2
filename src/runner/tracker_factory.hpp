// The needle tracker a condition's `tracker:` section asks for, and its lost-track policy. The
// trial runner makes one per trial, rendering through its worker's RenderRig.
#pragma once

#include <memory>

#include "description/config.hpp"
#include "execution/observation.hpp"
#include "render/render_rig.hpp"
#include "sim/scene.hpp"
#include "util/seed.hpp"
#include "vision/fused_tracker.hpp"
#include "vision/stereo_tracker.hpp"
#include "vision/tool_localization.hpp"
#include "vision/tracker.hpp"

namespace needlebench::runner {

// A trial's tracker and the endoscope it looks through (the SensorView's setup).
struct TrackerKit {
  std::unique_ptr<vision::NeedleTracker> tracker;
  vision::SensorSetup sensors;
};

// gaussian: vision::NoisyTracker along endo_left's axes, reading the truth from `world` (the
// paper's simulated sensor); stereo: vision::StereoTracker; fused: vision::FusedTracker. The
// image trackers see through a SensorView made with `sensors`: rendering through `rig` (the
// worker's, so that its GL context is made once per worker rather than once per trial; ~0.5 s;
// null: the view makes its own), with the hand-eye error drawn from `rng` before the tracker is
// made (seven draws; none for the Gaussian tracker, whose reports have no calibration error).
// The tracker keeps references to `rng` and `world`, which must outlive it.
TrackerKit makeTracker(const description::TrackerConfig& config, const sim::SceneSpec& scene,
                       const sim::World& world, util::Rng& rng,
                       std::shared_ptr<render::RenderRig> rig = nullptr);

// The stereo tracker's settings from the configuration (the rest at their defaults).
vision::StereoTrackerSettings stereoTrackerSettingsFor(const description::TrackerConfig& config);
// The fused tracker's: the stereo ones and the fused keys (the rest at their defaults).
vision::FusedTrackerSettings fusedTrackerSettingsFor(const description::TrackerConfig& config);

// Whether the tracker renders and looks at images (stereo, fused): it needs a RenderRig.
bool looksAtImages(description::TrackerType type);

// Tool localization (`tracker.tools`): the needle tracker's resolution and image knobs (stereo,
// fused; the Gaussian tracker's condition has none: clean images), the rest at their defaults.
vision::ToolLocalizationSettings toolLocalizationSettingsFor(
    const description::TrackerConfig& config);
// The condition's tool localizer, or null without `tracker.tools`. Given the needle tracker's
// SensorView, it sees the tools through the same hand-eye error as the tracker sees the needle.
// Keeps a reference to `rng` (the trial's `tools` stream), which must outlive it.
std::unique_ptr<vision::ToolLocalizer> makeToolLocalizer(const description::TrackerConfig& config,
                                                         util::Rng& rng);

// Lost-track handling: `retries` re-observations, `retry_wait` seconds apart (in steps of
// `timestep`). The Gaussian tracker is never lost, so for it this never waits.
execution::RetryPolicy retryPolicyFor(const description::TrackerConfig& config, double timestep);

}  // namespace needlebench::runner
