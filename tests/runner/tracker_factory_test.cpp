// The factory: the Gaussian tracker by default, the stereo one with its settings mapped, and
// the endoscope's setup (the hand-eye error drawn where the stereo tracker drew it itself).
#include "runner/tracker_factory.hpp"

#include <memory>

#include <gtest/gtest.h>

#include "sim/world.hpp"
#include "vision/stereo_tracker.hpp"

namespace needlebench::runner {
namespace {

struct Scene {
  std::shared_ptr<const sim::SceneModel> model =
      std::make_shared<const sim::SceneModel>(sim::SceneSpec{});
  sim::World world{model};
};

TEST(TrackerFactory, MapsTheStereoSettings) {
  description::TrackerConfig s;
  s.type = description::TrackerType::kStereo;
  s.width = 320;
  s.image_noise = 4.0;
  s.blur = 0.8;
  s.specular = 0.9;
  s.shininess = 0.7;
  s.hand_eye_rotation = 0.005;
  s.mask_instruments = false;
  s.particles = 64;
  s.lost_below = 0.4;
  s.retries = 2;
  s.retry_wait = 0.1;
  const vision::StereoTrackerSettings t = stereoTrackerSettingsFor(s);
  EXPECT_EQ(t.width, 320);
  EXPECT_DOUBLE_EQ(t.effects.noise_sigma, 4.0);
  EXPECT_DOUBLE_EQ(t.effects.blur_sigma_px, 0.8);
  ASSERT_TRUE(t.needle_finish.has_value());
  EXPECT_FLOAT_EQ(t.needle_finish->specular, 0.9f);
  EXPECT_FLOAT_EQ(t.needle_finish->shininess, 0.7f);
  EXPECT_LT(t.instrument_margin_px, 0);
  EXPECT_EQ(t.fit.particles, 64);
  EXPECT_DOUBLE_EQ(t.fit.lost_below, 0.4);
  const execution::RetryPolicy p = retryPolicyFor(s, 5e-4);
  EXPECT_EQ(p.retries, 2);
  EXPECT_EQ(p.wait_steps, 200);
}

TEST(TrackerFactory, MakesTheTrackerTheConfigurationNames) {
  sim::SceneSpec scene;
  Scene s;
  description::TrackerConfig config;
  config.sigma_depth = 0.002;
  util::Rng rng(3), stereo_rng(3);
  const TrackerKit gaussian = makeTracker(config, scene, s.world, rng);
  ASSERT_NE(dynamic_cast<vision::NoisyTracker*>(gaussian.tracker.get()), nullptr);
  // The Gaussian tracker draws nothing at construction and has no calibration error.
  EXPECT_EQ(rng(), util::Rng(3)());
  EXPECT_TRUE(gaussian.sensors.hand_eye_error.isApprox(geometry::Pose::Identity(), 0.0));
  config.type = description::TrackerType::kStereo;
  const auto rig = std::make_shared<render::RenderRig>();
  const TrackerKit stereo = makeTracker(config, scene, s.world, stereo_rng, rig);
  ASSERT_NE(dynamic_cast<vision::StereoTracker*>(stereo.tracker.get()), nullptr);
  EXPECT_EQ(stereo.sensors.rig, rig);
  // No GL until the first observation: making one is cheap and needs no context.
  EXPECT_TRUE(stereo.sensors.hand_eye_error.isApprox(geometry::Pose::Identity(), 0.0));
  // The stream as the stereo tracker drew it when it drew its own calibration error: seven
  // draws of it, then the fit's seed.
  util::Rng expected(3);
  vision::drawHandEyeError(0.0, 0.0, expected);
  expected();
  EXPECT_EQ(stereo_rng(), expected());
}

TEST(TrackerFactory, MapsAndMakesTheFusedTracker) {
  description::TrackerConfig config;
  config.type = description::TrackerType::kFused;
  config.width = 320;
  config.min_confidence = 0.4;
  config.max_sigma_position = 0.004;
  config.max_sigma_rotation = 0.25;
  config.process_sigma_position = 0.0005;
  config.process_sigma_rotation = 0.01;
  config.handoff_sigma_rotation = 0.3;
  const vision::FusedTrackerSettings f = fusedTrackerSettingsFor(config);
  EXPECT_EQ(f.stereo.width, 320);
  EXPECT_DOUBLE_EQ(f.min_confidence, 0.4);
  EXPECT_DOUBLE_EQ(f.max_sigma_position, 0.004);
  EXPECT_DOUBLE_EQ(f.max_sigma_rotation, 0.25);
  EXPECT_DOUBLE_EQ(f.process_sigma_position, 0.0005);
  EXPECT_DOUBLE_EQ(f.process_sigma_rotation, 0.01);
  EXPECT_DOUBLE_EQ(f.handoff_sigma_rotation, 0.3);
  EXPECT_TRUE(looksAtImages(description::TrackerType::kFused));
  EXPECT_TRUE(looksAtImages(description::TrackerType::kStereo));
  EXPECT_FALSE(looksAtImages(description::TrackerType::kGaussian));
  util::Rng rng(3);
  Scene s;
  const TrackerKit fused = makeTracker(config, sim::SceneSpec{}, s.world, rng);
  ASSERT_NE(dynamic_cast<vision::FusedTracker*>(fused.tracker.get()), nullptr);
  util::Rng expected(3);
  vision::drawHandEyeError(0.0, 0.0, expected);
  expected();
  EXPECT_EQ(rng(), expected());
}

// Tool localization: none unless asked for; the image knobs of an image tracker (its needle
// finish too), none of the Gaussian one's; no draw from the generator at construction (the
// trial's `tools` stream is drawn only by noisy looks). The hand-eye error it sees through is the
// view's: the one drawn for the needle tracker, of the condition's sigmas.
TEST(TrackerFactory, MakesTheToolLocalizerOnlyWhenAskedAndDrawsTheHandEyeError) {
  description::TrackerConfig c;
  c.type = description::TrackerType::kStereo;
  c.image_noise = 6.0;
  c.specular = 0.9;
  c.hand_eye_rotation = 0.005;
  c.hand_eye_translation = 0.001;
  Scene s;
  util::Rng tracker_rng(3), tools_rng(4);
  const TrackerKit kit = makeTracker(c, sim::SceneSpec{}, s.world, tracker_rng);
  util::Rng drawn(3);
  EXPECT_TRUE(
      kit.sensors.hand_eye_error.isApprox(vision::drawHandEyeError(0.005, 0.001, drawn), 0.0));
  EXPECT_FALSE(kit.sensors.hand_eye_error.isApprox(geometry::Pose::Identity()));
  EXPECT_EQ(makeToolLocalizer(c, tools_rng), nullptr);
  c.tools = true;
  const auto tools = makeToolLocalizer(c, tools_rng);
  ASSERT_NE(tools, nullptr);
  EXPECT_DOUBLE_EQ(tools->settings().effects.noise_sigma, 6.0);
  ASSERT_TRUE(tools->settings().needle_finish.has_value());
  EXPECT_FLOAT_EQ(tools->settings().needle_finish->specular, 0.9f);
  EXPECT_EQ(tools_rng(), util::Rng(4)());
  c.type = description::TrackerType::kGaussian;
  EXPECT_DOUBLE_EQ(toolLocalizationSettingsFor(c).effects.noise_sigma, 0.0);
  EXPECT_FALSE(toolLocalizationSettingsFor(c).needle_finish.has_value());
  const TrackerKit gaussian = makeTracker(c, sim::SceneSpec{}, s.world, tracker_rng);
  EXPECT_TRUE(gaussian.sensors.hand_eye_error.isApprox(geometry::Pose::Identity(), 0.0));
}

}  // namespace
}  // namespace needlebench::runner
