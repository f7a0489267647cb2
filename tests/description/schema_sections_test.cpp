// schema.cpp through the loader: the tracker section and its type.
#include "description/config.hpp"

#include <gtest/gtest.h>

#include <string>

#include "config_fixture.hpp"
#include "util/error.hpp"

namespace needlebench::description {
namespace {

class SectionsTest : public ConfigTest {};

TEST_F(SectionsTest, StereoTrackerKeysAreReadAndGaussianRowsInheritThemUnused) {
  const ExperimentConfig c = loadExperiment(
      write("t.yaml",
            "name: v\n"
            "tracker: {type: stereo, width: 320, height: 240, image_noise: 4, blur: 0.8,\n"
            "          specular: 0.9, shininess: 0.7, hand_eye_rotation: 0.005,\n"
            "          hand_eye_translation: 0.001, mask_instruments: false, particles: 64,\n"
            "          lost_below: 0.4, retries: 2, retry_wait: 0.1}\n"
            "conditions:\n"
            "  - label: stereo\n"
            "  - label: gaussian\n"
            "    tracker: {type: gaussian, sigma_depth: 0.0006}\n"));
  const TrackerConfig& s = c.conditions[0].tracker;
  EXPECT_EQ(s.type, TrackerType::kStereo);
  EXPECT_EQ(s.width, 320);
  EXPECT_EQ(s.height, 240);
  EXPECT_DOUBLE_EQ(s.image_noise, 4.0);
  EXPECT_DOUBLE_EQ(s.blur, 0.8);
  ASSERT_TRUE(s.specular.has_value());
  EXPECT_DOUBLE_EQ(*s.specular, 0.9);
  EXPECT_DOUBLE_EQ(s.shininess, 0.7);
  EXPECT_DOUBLE_EQ(s.hand_eye_rotation, 0.005);
  EXPECT_DOUBLE_EQ(s.hand_eye_translation, 0.001);
  EXPECT_FALSE(s.mask_instruments);
  EXPECT_EQ(s.particles, 64);
  EXPECT_DOUBLE_EQ(s.lost_below, 0.4);
  EXPECT_EQ(s.retries, 2);
  EXPECT_DOUBLE_EQ(s.retry_wait, 0.1);
  const TrackerConfig& g = c.conditions[1].tracker;
  EXPECT_EQ(g.type, TrackerType::kGaussian);
  EXPECT_DOUBLE_EQ(g.sigma_depth, 0.0006);
  EXPECT_EQ(g.width, 320);  // inherited, unused by the Gaussian tracker
}

TEST_F(SectionsTest, TrackerDefaultsToTodaysGaussianTracker) {
  const ExperimentConfig c = loadExperiment(write("d.yaml", "name: d\nconditions: [{label: a}]\n"));
  const TrackerConfig& t = c.conditions[0].tracker;
  EXPECT_EQ(t.type, TrackerType::kGaussian);
  EXPECT_FALSE(t.specular.has_value());
  EXPECT_EQ(t.width, 640);
  EXPECT_EQ(t.height, 480);
  EXPECT_EQ(std::string(trackerTypeName(t.type)), "gaussian");
}

TEST_F(SectionsTest, BadTrackerKeysNameFileLineColumnAndKey) {
  std::string m =
      errorOf("name: t\ntracker: {type: stereo, sigma_depth: 0.001}\nconditions: [{label: a}]\n");
  EXPECT_NE(m.find(":2:38: key 'tracker.sigma_depth': not a key of the stereo tracker"),
            std::string::npos)
      << m;
  m = errorOf("name: t\nconditions:\n  - label: a\n    tracker: {type: gaussian, blur: 1}\n");
  EXPECT_NE(m.find("key 'conditions[0].tracker.blur': not a key of the gaussian tracker"),
            std::string::npos)
      << m;
  m = errorOf("name: t\ntracker: {type: sterio}\nconditions: [{label: a}]\n");
  EXPECT_NE(m.find("key 'tracker.type': expected one of gaussian, stereo, fused, got 'sterio'"),
            std::string::npos)
      << m;
  m = errorOf("name: t\ntracker: {width: 2000}\nconditions: [{label: a}]\n");
  EXPECT_NE(m.find("key 'tracker.width': must be in [64, 1280], got 2000"), std::string::npos) << m;
  m = errorOf("name: t\ntracker: {hand_eye_rotation: -0.1}\nconditions: [{label: a}]\n");
  EXPECT_NE(m.find("key 'tracker.hand_eye_rotation'"), std::string::npos) << m;
}

}  // namespace
TEST_F(SectionsTest, FusedTrackerReadsTheStereoKeysAndItsOwnStrictly) {
  const ExperimentConfig c = loadExperiment(
      write("f.yaml",
            "name: f\n"
            "tracker: {type: fused, width: 320, min_confidence: 0.4, max_sigma_position: 0.004,\n"
            "          max_sigma_rotation: 0.25, process_sigma_position: 0.0005,\n"
            "          process_sigma_rotation: 0.01, handoff_sigma_rotation: 0.3}\n"
            "conditions: [{label: a}]\n"));
  const TrackerConfig& t = c.conditions[0].tracker;
  EXPECT_EQ(t.type, TrackerType::kFused);
  EXPECT_EQ(std::string(trackerTypeName(t.type)), "fused");
  EXPECT_EQ(t.width, 320);
  EXPECT_DOUBLE_EQ(t.min_confidence, 0.4);
  EXPECT_DOUBLE_EQ(t.max_sigma_position, 0.004);
  EXPECT_DOUBLE_EQ(t.max_sigma_rotation, 0.25);
  EXPECT_DOUBLE_EQ(t.process_sigma_position, 0.0005);
  EXPECT_DOUBLE_EQ(t.process_sigma_rotation, 0.01);
  EXPECT_DOUBLE_EQ(t.handoff_sigma_rotation, 0.3);
  std::string m =
      errorOf("name: t\ntracker: {type: stereo, min_confidence: 0.4}\nconditions: [{label: a}]\n");
  EXPECT_NE(m.find("key 'tracker.min_confidence': not a key of the stereo tracker"),
            std::string::npos)
      << m;
  m = errorOf("name: t\ntracker: {type: fused, sigma_depth: 0.001}\nconditions: [{label: a}]\n");
  EXPECT_NE(m.find("key 'tracker.sigma_depth': not a key of the fused tracker"), std::string::npos)
      << m;
  m = errorOf("name: t\ntracker: {type: fused, max_sigma_rotation: 2}\nconditions: [{label: a}]\n");
  EXPECT_NE(m.find("key 'tracker.max_sigma_rotation'"), std::string::npos) << m;
  m = errorOf("name: t\ntracker: {type: fused, gate: 3}\nconditions: [{label: a}]\n");
  EXPECT_NE(m.find("tracker.gate"), std::string::npos) << m;
}

}  // namespace needlebench::description
