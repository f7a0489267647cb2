#include "runner/tracker_factory.hpp"

#include <cmath>

namespace needlebench::runner {

vision::StereoTrackerSettings stereoTrackerSettingsFor(const description::TrackerConfig& config) {
  vision::StereoTrackerSettings s;
  s.width = config.width;
  s.height = config.height;
  s.effects.noise_sigma = config.image_noise;
  s.effects.blur_sigma_px = config.blur;
  if (config.specular) {
    s.needle_finish = render::SurfaceFinish{static_cast<float>(*config.specular),
                                            static_cast<float>(config.shininess)};
  }
  if (!config.mask_instruments) s.instrument_margin_px = -1;
  s.fit.particles = config.particles;
  s.fit.lost_below = config.lost_below;
  return s;
}

vision::FusedTrackerSettings fusedTrackerSettingsFor(const description::TrackerConfig& config) {
  vision::FusedTrackerSettings s;
  s.stereo = stereoTrackerSettingsFor(config);
  s.min_confidence = config.min_confidence;
  s.max_sigma_position = config.max_sigma_position;
  s.max_sigma_rotation = config.max_sigma_rotation;
  s.process_sigma_position = config.process_sigma_position;
  s.process_sigma_rotation = config.process_sigma_rotation;
  s.handoff_sigma_rotation = config.handoff_sigma_rotation;
  return s;
}

bool looksAtImages(description::TrackerType type) {
  return type != description::TrackerType::kGaussian;
}

vision::ToolLocalizationSettings toolLocalizationSettingsFor(
    const description::TrackerConfig& config) {
  vision::ToolLocalizationSettings s;
  if (!looksAtImages(config.type)) return s;
  const vision::StereoTrackerSettings stereo = stereoTrackerSettingsFor(config);
  s.width = stereo.width;
  s.height = stereo.height;
  s.multisamples = stereo.multisamples;
  s.shadows = stereo.shadows;
  s.effects = stereo.effects;
  s.needle_finish = stereo.needle_finish;
  return s;
}

std::unique_ptr<vision::ToolLocalizer> makeToolLocalizer(const description::TrackerConfig& config,
                                                         util::Rng& rng) {
  if (!config.tools) return nullptr;
  return std::make_unique<vision::ToolLocalizer>(toolLocalizationSettingsFor(config), rng);
}

TrackerKit makeTracker(const description::TrackerConfig& config, const sim::SceneSpec& scene,
                       const sim::World& world, util::Rng& rng,
                       std::shared_ptr<render::RenderRig> rig) {
  TrackerKit kit;
  kit.sensors.rig = std::move(rig);
  if (looksAtImages(config.type)) {
    // First on the tracker's stream, where the stereo tracker drew it when it drew its own.
    kit.sensors.hand_eye_error =
        vision::drawHandEyeError(config.hand_eye_rotation, config.hand_eye_translation, rng);
  }
  if (config.type == description::TrackerType::kFused) {
    kit.tracker = std::make_unique<vision::FusedTracker>(fusedTrackerSettingsFor(config),
                                                         scene.needle.shape, rng);
  } else if (config.type == description::TrackerType::kStereo) {
    kit.tracker = std::make_unique<vision::StereoTracker>(stereoTrackerSettingsFor(config),
                                                          scene.needle.shape, rng);
  } else {
    const uncertainty::TrackingNoiseSpec noise{config.sigma_rotation, config.sigma_depth,
                                               config.sigma_lateral};
    kit.tracker = std::make_unique<vision::NoisyTracker>(noise, sim::endoscopeCameraPose(scene, 0),
                                                         rng, world);
  }
  return kit;
}

execution::RetryPolicy retryPolicyFor(const description::TrackerConfig& config, double timestep) {
  execution::RetryPolicy p;
  p.retries = config.retries;
  p.wait_steps = static_cast<int>(std::lround(config.retry_wait / timestep));
  return p;
}

}  // namespace needlebench::runner
