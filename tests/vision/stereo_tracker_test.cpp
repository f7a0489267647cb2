// The stereo tracker in the loop's terms: a held needle rendered from the physics state, fitted
// and reported in the robot frame; lost when out of view; deterministic with the noise off; the
// same in two threads as in one; a calibration error moving the report as it should; and the
// instrument mask drawn where the robot believes its tools are.
#include "vision/stereo_tracker.hpp"

#include <cstring>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "geometry/needle_arc.hpp"
#include "held_needle.hpp"
#include "uncertainty/perturbation.hpp"
#include "vision/instrument_mask.hpp"
#include "vision/needle_segmentation.hpp"

namespace needlebench::vision {
namespace {

using geometry::Pose;

bool samePose(const Pose& a, const Pose& b) {
  return std::memcmp(a.matrix().data(), b.matrix().data(), sizeof(double) * 16) == 0;
}

TEST(StereoTracker, ReportsAHeldNeedleNearTheTruthAndLeavesTheWorldAlone) {
  HeldNeedle h;
  const std::vector<double> qpos(h.bench.world.data()->qpos,
                                 h.bench.world.data()->qpos + h.bench.world.model()->nq);
  util::Rng rng = util::makeStream(1, "tracker");
  const SensorView view = h.view(rng);
  StereoTracker tracker(StereoTrackerSettings{}, h.bench.grasps.shape(), rng);
  const NeedleObservation o = tracker.track(view, h.hint());
  ASSERT_FALSE(o.lost) << o.why;
  const geometry::PoseError e = geometry::poseError(o.needle, h.truth);
  // Measured 0.51 mm and 0.017 rad (the prior was 0.2 rad off).
  EXPECT_LT(e.position, 0.0015);
  EXPECT_LT(e.rotation, 0.04);
  EXPECT_GT(o.confidence, 0.6);
  // Only the windows around the prior were rendered.
  EXPECT_LT(tracker.lastDetail().windows[0].area(), 640 * 480 / 2);
  for (std::size_t i = 0; i < qpos.size(); ++i) {
    ASSERT_EQ(qpos[i], h.bench.world.data()->qpos[i]) << "qpos[" << i << "] changed";
  }
}

TEST(StereoTracker, NoiseOffGivesTheSameEstimateTwiceAndNoiseOnDoesNot) {
  HeldNeedle h;
  util::Rng rng = util::makeStream(2, "tracker");
  const SensorView view = h.view(rng);
  StereoTracker quiet(StereoTrackerSettings{}, h.bench.grasps.shape(), rng);
  const NeedleObservation a = quiet.track(view, h.hint());
  quiet.forget();
  const NeedleObservation b = quiet.track(view, h.hint());
  EXPECT_TRUE(samePose(a.needle, b.needle));
  EXPECT_EQ(a.confidence, b.confidence);
  // With its last estimate as a further seed the third look starts elsewhere but ends close
  // (measured 0.15 mm).
  const NeedleObservation c = quiet.track(view, h.hint());
  EXPECT_LT(geometry::poseError(a.needle, c.needle).position, 5e-4);

  StereoTrackerSettings noisy_settings;
  noisy_settings.effects.noise_sigma = 6.0;
  util::Rng noisy_rng = util::makeStream(2, "tracker");
  const SensorView noisy_view = h.view(noisy_rng);
  StereoTracker noisy(noisy_settings, h.bench.grasps.shape(), noisy_rng);
  const NeedleObservation n1 = noisy.track(noisy_view, h.hint());
  noisy.forget();
  const NeedleObservation n2 = noisy.track(noisy_view, h.hint());
  ASSERT_FALSE(n1.lost || n2.lost);
  EXPECT_FALSE(samePose(n1.needle, n2.needle));
  // Still on the needle: measured 1.2 mm from the truth.
  EXPECT_LT(geometry::poseError(n1.needle, h.truth).position, 0.002);
}

TEST(StereoTracker, NeedleOutOfViewIsLost) {
  HeldNeedle h;
  util::Rng rng = util::makeStream(3, "tracker");
  const SensorView view = h.view(rng);
  StereoTracker tracker(StereoTrackerSettings{}, h.bench.grasps.shape(), rng);
  // Far to the side of the endoscope's field of view (about +-4 cm at the workspace).
  const Pose away = Pose(Eigen::Translation3d(0.15, 0.0, 0.0)) * h.truth;
  h.bench.world.setNeedlePose(away);
  h.bench.world.forward();
  TrackingHint hint;
  hint.prior = away;
  const NeedleObservation o = tracker.track(view, hint);
  EXPECT_TRUE(o.lost);
  EXPECT_EQ(o.confidence, 0.0);
  EXPECT_NE(o.why.find("not seen"), std::string::npos) << o.why;
  // It looked at the whole image before giving up.
  EXPECT_EQ(tracker.lastDetail().windows[0], cv::Rect(0, 0, 640, 480));
}

TEST(StereoTracker, TwoTrackersInTwoThreadsGiveWhatOneThreadGives) {
  HeldNeedle first(HeldNeedle::kSeed);
  HeldNeedle second(7);
  const auto observe = [](HeldNeedle& h, std::uint64_t seed, NeedleObservation& out) {
    util::Rng rng = util::makeStream(seed, "tracker");
    const SensorView view = h.view(rng);
    StereoTracker tracker(StereoTrackerSettings{}, h.bench.grasps.shape(), rng);
    out = tracker.track(view, h.hint());
  };
  NeedleObservation one_a, one_b, two_a, two_b;
  observe(first, 10, one_a);
  observe(second, 11, one_b);
  std::thread ta([&] { observe(first, 10, two_a); });
  std::thread tb([&] { observe(second, 11, two_b); });
  ta.join();
  tb.join();
  EXPECT_TRUE(samePose(one_a.needle, two_a.needle));
  EXPECT_TRUE(samePose(one_b.needle, two_b.needle));
  EXPECT_EQ(one_a.lost, two_a.lost);
  EXPECT_EQ(one_b.lost, two_b.lost);
  EXPECT_FALSE(samePose(one_a.needle, one_b.needle));
}

TEST(StereoTracker, HandEyeErrorMovesTheReportWithTheBelievedCamera) {
  HeldNeedle h;
  util::Rng rng = util::makeStream(5, "tracker");
  util::Rng draws = rng;
  const Pose error = drawHandEyeError(0.01, 0.002, draws);
  const SensorView view = h.view(rng, 0.01, 0.002);
  StereoTracker tracker(StereoTrackerSettings{}, h.bench.grasps.shape(), rng);
  EXPECT_GT(error.translation().norm(), 1e-4);
  // What a perfect fit in the camera frame reports through the believed camera pose.
  const Pose world_T_left = sim::endoscopeCameraPose(h.bench.scene->spec(), 0);
  const Pose expected = world_T_left * error * world_T_left.inverse() * h.truth;
  // The prior comes from the robot's side (kinematics and the planned grasp): seen through the
  // wrong calibration it is off by the error as well, and the images win.
  const NeedleObservation o = tracker.track(view, h.hint());
  ASSERT_FALSE(o.lost) << o.why;
  EXPECT_LT(geometry::poseError(o.needle, expected).position, 0.0015);
  EXPECT_LT(geometry::poseError(o.needle, expected).rotation, 0.04);
  // And the calibration error shows against the truth: measured 4.2 mm (0.4 mm from expected).
  EXPECT_GT(geometry::poseError(o.needle, h.truth).position, 0.002);
}

// The instruments are masked where the robot believes its tools are (joint readings through the
// nominal kinematics and bases), not where they truly are: a calibration error of the holding
// arm's base, 8 mm across the view (~35 px), moves the true instrument and leaves the mask.
TEST(StereoTracker, TheInstrumentMaskSitsWhereTheRobotBelievesItsToolsAre) {
  HeldNeedle h;
  sim::World& world = h.bench.world;
  const int arm = h.state.arm;
  util::Rng rng = util::makeStream(6, "tracker");
  const SensorView view = h.view(rng);
  StereoTracker tracker(StereoTrackerSettings{}, h.bench.grasps.shape(), rng);
  const std::vector<int> geoms = distalInstrumentGeoms(world.model(), world.index());
  const auto trueMask = [&] {
    return instrumentMask(world.model(), world.data(), geoms,
                          tracker.lastDetail().believed_cameras[0], 3);
  };
  const auto overlap = [](const cv::Mat& a, const cv::Mat& b) {
    return static_cast<double>(cv::countNonZero(a & b)) / cv::countNonZero(a | b);
  };
  tracker.track(view, h.hint());
  const cv::Mat exact = tracker.lastDetail().excluded[0].clone();
  ASSERT_GT(cv::countNonZero(exact), 500);
  // Exact calibration: belief and truth agree.
  EXPECT_GT(overlap(exact, trueMask()), 0.99);

  // The true base moves 8 mm along the camera's image x axis; the readings stay.
  const Pose camera = tracker.lastDetail().believed_cameras[0].world_T_camera;
  const Pose rcm = world.rcmPose(arm);
  sim::ArmError error;
  error.base.translation() = rcm.linear().transpose() * camera.linear().col(0) * 0.008;
  const robot::JointVector readings = world.armJoints(arm);
  world.setArmError(arm, error);
  ASSERT_EQ(world.armJoints(arm), readings);
  ASSERT_GT((world.rcmPose(arm).translation() - rcm.translation()).norm(), 0.0079);
  tracker.track(view, h.hint());
  const cv::Mat believed = tracker.lastDetail().excluded[0];
  // The mask is where it was (the robot believes nothing moved) ...
  EXPECT_EQ(cv::countNonZero(believed != exact), 0);
  // ... and off the true instruments (both arms' are in the mask; one of them moved).
  EXPECT_LT(overlap(believed, trueMask()), 0.8);
}

}  // namespace
}  // namespace needlebench::vision
