// The factory: the Gaussian tracker by default, the stereo one with its settings mapped.
#include "experiment/tracker_factory.hpp"

#include <gtest/gtest.h>

#include "vision/stereo_tracker.hpp"

namespace needlebench::experiment {
namespace {

TEST(TrackerFactory, MapsTheStereoSettings) {
  TrackerConfig s;
  s.type = TrackerType::kStereo;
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
  EXPECT_DOUBLE_EQ(t.hand_eye_sigma_rotation, 0.005);
  EXPECT_LT(t.instrument_margin_px, 0);
  EXPECT_EQ(t.fit.particles, 64);
  EXPECT_DOUBLE_EQ(t.fit.lost_below, 0.4);
  const execution::RetryPolicy p = retryPolicyFor(s, 5e-4);
  EXPECT_EQ(p.retries, 2);
  EXPECT_EQ(p.wait_steps, 200);
}

TEST(TrackerFactory, MakesTheTrackerTheConfigurationNames) {
  sim::SceneSpec scene;
  TrackerConfig config;
  config.sigma_depth = 0.002;
  util::Rng rng(3), stereo_rng(3);
  const auto gaussian = makeTracker(config, scene, rng);
  ASSERT_NE(dynamic_cast<vision::NoisyTracker*>(gaussian.get()), nullptr);
  config.type = TrackerType::kStereo;
  const auto stereo = makeTracker(config, scene, stereo_rng);
  ASSERT_NE(dynamic_cast<vision::StereoTracker*>(stereo.get()), nullptr);
  // No GL until the first observation: making one is cheap and needs no context.
  EXPECT_TRUE(dynamic_cast<vision::StereoTracker*>(stereo.get())
                  ->handEyeError()
                  .isApprox(geometry::Pose::Identity(), 0.0));
}

TEST(TrackerFactory, MapsAndMakesTheFusedTracker) {
  TrackerConfig config;
  config.type = TrackerType::kFused;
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
  EXPECT_TRUE(looksAtImages(TrackerType::kFused));
  EXPECT_TRUE(looksAtImages(TrackerType::kStereo));
  EXPECT_FALSE(looksAtImages(TrackerType::kGaussian));
  util::Rng rng(3);
  const auto fused = makeTracker(config, sim::SceneSpec{}, rng);
  ASSERT_NE(dynamic_cast<vision::FusedTracker*>(fused.get()), nullptr);
}

// Tool localization: none unless asked for; the image knobs of an image tracker, none of the
// Gaussian one's; the needle tracker's hand-eye error; and no draw from the generator at
// construction (the trial's `tools` stream is drawn only by noisy looks).
TEST(TrackerFactory, MakesTheToolLocalizerOnlyWhenAskedWithTheTrackersHandEye) {
  TrackerConfig c;
  c.type = TrackerType::kStereo;
  c.image_noise = 6.0;
  c.hand_eye_rotation = 0.005;
  c.hand_eye_translation = 0.001;
  util::Rng tracker_rng(3), tools_rng(4);
  const auto tracker = makeTracker(c, sim::SceneSpec{}, tracker_rng);
  EXPECT_EQ(makeToolLocalizer(c, *tracker, tools_rng, nullptr), nullptr);
  c.tools = true;
  const auto tools = makeToolLocalizer(c, *tracker, tools_rng, nullptr);
  ASSERT_NE(tools, nullptr);
  EXPECT_DOUBLE_EQ(tools->settings().effects.noise_sigma, 6.0);
  EXPECT_EQ(tools_rng(), util::Rng(4)());
  const auto& stereo = dynamic_cast<const vision::StereoTracker&>(*tracker);
  EXPECT_FALSE(stereo.handEyeError().isApprox(geometry::Pose::Identity()));
  EXPECT_TRUE(tools->handEyeError().isApprox(stereo.handEyeError()));
  c.type = TrackerType::kGaussian;
  EXPECT_DOUBLE_EQ(toolLocalizationSettingsFor(c).effects.noise_sigma, 0.0);
  const auto gaussian = makeTracker(c, sim::SceneSpec{}, tracker_rng);
  EXPECT_TRUE(makeToolLocalizer(c, *gaussian, tools_rng, nullptr)
                  ->handEyeError()
                  .isApprox(geometry::Pose::Identity()));
}

}  // namespace
}  // namespace needlebench::experiment
