// The fused tracker: a held needle's grasp offset carried by the joint readings while the needle
// is hidden, its reported uncertainty growing until the track is lost; a slip followed within a
// few looks; the offset handed from jaw to jaw at a handoff; a free needle tracked as the stereo
// tracker tracks it.
#include "vision/fused_tracker.hpp"

#include <cmath>
#include <vector>

#include <gtest/gtest.h>

#include "geometry/needle_arc.hpp"
#include "held_needle.hpp"

namespace needlebench::vision {
namespace {

using geometry::Pose;
using geometry::Vec3;

// Hides the needle from the endoscope: its geoms go to a group the renderer does not draw.
void hideNeedle(sim::World& world) {
  mjModel* m = world.model();
  for (int g = 0; g < m->ngeom; ++g) {
    for (const int body : world.index().segment_body) {
      if (m->geom_bodyid[g] == body) m->geom_group[g] = 5;
    }
  }
}

// Moves the holding arm by `dq` (teleport) and the needle with its jaws, rigidly.
void moveHeld(HeldNeedle& h, const robot::JointVector& dq) {
  sim::World& world = h.bench.world;
  const int arm = h.state.arm;
  const Pose tip_T_needle = world.toolTipPose(arm).inverse() * world.needlePose();
  world.setArmJoints(arm, world.armJoints(arm) + dq);
  world.forward();
  world.setNeedlePose(world.toolTipPose(arm) * tip_T_needle);
  world.forward();
}

TEST(FusedTracker, AHiddenNeedleIsCarriedByTheJointReadingsWithGrowingUncertainty) {
  HeldNeedle h;
  util::Rng rng = util::makeStream(1, "tracker");
  const SensorView view = h.view(rng);
  FusedTracker tracker(FusedTrackerSettings{}, h.bench.grasps.shape(), rng);
  NeedleObservation o;
  for (int look = 0; look < 3; ++look) {
    o = tracker.track(view, h.heldHint());
    ASSERT_FALSE(o.lost) << o.why;
    EXPECT_TRUE(tracker.lastLook().fit_used) << look;
  }
  // Measured 0.43 mm / 0.013 rad, reported sigma 0.74 mm / 0.023 rad (the prior was 0.2 rad off).
  const geometry::PoseError seen = geometry::poseError(o.needle, h.bench.world.needlePose());
  EXPECT_LT(seen.position, 0.0015);
  EXPECT_LT(seen.rotation, 0.04);

  hideNeedle(h.bench.world);
  robot::JointVector dq = robot::JointVector::Zero();
  dq(0) = 0.02;  // outer yaw
  dq(3) = 0.05;  // tool roll
  double sigma_position = o.sigma_position, sigma_rotation = o.sigma_rotation;
  constexpr int kHidden = 6;
  for (int look = 0; look < kHidden; ++look) {
    moveHeld(h, dq);
    o = tracker.track(view, h.heldHint());
    EXPECT_FALSE(tracker.lastLook().fit_used);
    ASSERT_FALSE(o.lost) << look << ": " << o.why;
    // The stated bound: the error of the last seen estimate, carried exactly by the kinematics
    // (no calibration error here), within 0.1 mm / 0.005 rad.
    const geometry::PoseError e = geometry::poseError(o.needle, h.bench.world.needlePose());
    EXPECT_LT(e.position, seen.position + 1e-4) << look;
    EXPECT_LT(e.rotation, seen.rotation + 0.005) << look;
    EXPECT_GT(o.sigma_position, sigma_position) << look;
    EXPECT_GT(o.sigma_rotation, sigma_rotation) << look;
    sigma_position = o.sigma_position;
    sigma_rotation = o.sigma_rotation;
  }
  // 6 looks of 0.02 rad process noise on top of the updated uncertainty (measured: the error
  // stays 0.43 mm / 0.013 rad while the reported sigma grows to 1.23 mm / 0.054 rad).
  EXPECT_GT(sigma_rotation, std::sqrt(kHidden) * 0.02);

  // Beyond the bounds the track is lost, and says why.
  FusedTrackerSettings tight;
  tight.prior_sigma_rotation = 0.05;
  tight.max_sigma_rotation = 0.1;
  util::Rng rng2 = util::makeStream(1, "tracker");
  const SensorView strict_view = h.view(rng2);
  FusedTracker strict(tight, h.bench.grasps.shape(), rng2);
  int looks = 0;
  do {
    o = strict.track(strict_view, h.heldHint());
    ++looks;
  } while (!o.lost && looks < 50);
  EXPECT_TRUE(o.lost);
  // Variance 0.05^2 + k 0.02^2 passes 0.1^2 at the 19th look (nothing seen starts the filter
  // from the prior, then every look adds its process noise).
  EXPECT_EQ(looks, 19);
  EXPECT_NE(o.why.find("uncertainty beyond bounds"), std::string::npos) << o.why;
  EXPECT_GT(o.sigma_rotation, 0.1);
}

TEST(FusedTracker, FollowsASlipInTheJawsWithinAFewLooks) {
  HeldNeedle h;
  util::Rng rng = util::makeStream(2, "tracker");
  const SensorView view = h.view(rng);
  FusedTracker tracker(FusedTrackerSettings{}, h.bench.grasps.shape(), rng);
  for (int look = 0; look < 3; ++look) {
    ASSERT_FALSE(tracker.track(view, h.heldHint()).lost);
  }
  // The needle turns 0.15 rad in the jaws about its normal at the grasp point.
  const Pose grasp = h.graspPoint();
  const Pose slipped = geometry::rotateAboutWorldAxis(
      h.bench.world.needlePose(), grasp.translation(), grasp.linear().col(2), 0.15);
  h.bench.world.setNeedlePose(slipped);
  h.bench.world.forward();
  // n: followed within this many looks (measured: 0.096, 0.063, 0.043, 0.035, 0.030 rad after
  // looks 1 to 5, every fit inside the gate).
  constexpr int kLooks = 5;
  int followed_at = -1;
  for (int look = 1; look <= kLooks; ++look) {
    const NeedleObservation o = tracker.track(view, h.heldHint());
    ASSERT_FALSE(o.lost) << o.why;
    const geometry::PoseError e = geometry::poseError(o.needle, slipped);
    if (followed_at < 0 && e.position < 0.0015 && e.rotation < 0.04) followed_at = look;
  }
  EXPECT_GT(followed_at, 0) << "not followed within " << kLooks << " looks";
  const geometry::PoseError last =
      geometry::poseError(tracker.track(view, h.heldHint()).needle, slipped);
  EXPECT_LT(last.rotation, 0.04);
}

TEST(FusedTracker, AHandoffStartsTheReceivingJawFromTheLastEstimate) {
  HeldNeedle h;
  util::Rng rng = util::makeStream(3, "tracker");
  const SensorView view = h.view(rng);
  FusedTracker tracker(FusedTrackerSettings{}, h.bench.grasps.shape(), rng);
  const NeedleObservation before = tracker.track(view, h.heldHint());
  ASSERT_FALSE(before.lost) << before.why;
  const Matrix6 p_before = tracker.covariance();
  const Pose offset_before = tracker.offset();
  HandoffNotice notice;
  notice.giving = h.state.arm;
  notice.receiving = 1 - h.state.arm;
  notice.giving_tip = h.believedTip();
  // A receiving tip somewhere near the needle, turned.
  notice.receiving_tip = Pose(Eigen::Translation3d(0.01, -0.005, 0.003)) * notice.giving_tip *
                         Pose(Eigen::AngleAxisd(1.2, Vec3(0.3, 1.0, -0.2).normalized()));
  tracker.handedOff(notice);
  EXPECT_EQ(tracker.arm(), notice.receiving);
  // The same needle, now in the receiving jaw's terms.
  const Pose world_after = notice.receiving_tip * tracker.offset();
  EXPECT_LT(geometry::poseError(world_after, before.needle).position, 1e-12);
  EXPECT_LT(geometry::poseError(world_after, before.needle).rotation, 1e-9);
  // Its uncertainty: the giving jaw's carried over (rotation invariant under the change of
  // frame) plus the handoff's.
  const double expected = std::sqrt(std::pow(FusedTracker::sigmaRotation(p_before), 2) +
                                    std::pow(FusedTrackerSettings{}.handoff_sigma_rotation, 2));
  EXPECT_NEAR(FusedTracker::sigmaRotation(tracker.covariance()), expected, 1e-9);
  EXPECT_GT(FusedTracker::sigmaPosition(tracker.covariance(), tracker.offset()),
            FusedTracker::sigmaPosition(p_before, offset_before));
}

TEST(FusedTracker, AFreeNeedleIsTrackedAsTheStereoTrackerTracksIt) {
  HeldNeedle h;
  util::Rng a = util::makeStream(4, "tracker");
  util::Rng b = util::makeStream(4, "tracker");
  const SensorView fused_view = h.view(a);
  FusedTracker fused(FusedTrackerSettings{}, h.bench.grasps.shape(), a);
  const SensorView stereo_view = h.view(b);
  StereoTracker stereo(StereoTrackerSettings{}, h.bench.grasps.shape(), b);
  const NeedleObservation f = fused.track(fused_view, h.hint());  // no holding tip
  const NeedleObservation s = stereo.track(stereo_view, h.hint());
  EXPECT_FALSE(fused.lastLook().held);
  EXPECT_EQ(f.needle.matrix(), s.needle.matrix());
  EXPECT_EQ(f.confidence, s.confidence);
  EXPECT_GT(f.sigma_position, 0.0);
}

// On the tissue background (scene.background: tissue) the fused tracker keeps held needles:
// three looks at each of four held poses from the problem generator (fixed seeds), none lost,
// the last look within 1.5 mm / 0.05 rad on three of them. Measured (last look): seed 4
// 0.56 mm / 0.017 rad, 6 0.11 mm / 0.005 rad, 7 1.11 mm / 0.038 rad; seed 5 9.5 mm /
// 0.28 rad, a wrong fit on the tissue that the gate accepted (on the checkerboard the same pose
// is 0.02 mm / 0.011 rad): the tissue scene's failure mode, counted here so that a change to
// it shows.
TEST(FusedTracker, TracksHeldNeedlesOnTissue) {
  sim::SceneSpec spec;
  spec.background = sim::Background::kTissue;
  int within = 0;
  for (const std::uint64_t seed : {4u, 5u, 6u, 7u}) {
    HeldNeedle h(seed, spec);
    util::Rng rng = util::makeStream(seed, "tracker");
    const SensorView view = h.view(rng);
    FusedTracker tracker(FusedTrackerSettings{}, h.bench.grasps.shape(), rng);
    NeedleObservation o;
    for (int look = 0; look < 3; ++look) {
      o = tracker.track(view, h.heldHint());
      ASSERT_FALSE(o.lost) << seed << ": " << o.why;
    }
    const geometry::PoseError e = geometry::poseError(o.needle, h.bench.world.needlePose());
    within += e.position < 0.0015 && e.rotation < 0.05;
  }
  EXPECT_EQ(within, 3);
}

TEST(FusedTracker, RejectsBadSettings) {
  util::Rng rng(1);
  FusedTrackerSettings s;
  s.min_confidence = 0.0;
  EXPECT_THROW(FusedTracker(s, geometry::NeedleShape{}, rng), std::invalid_argument);
  s = FusedTrackerSettings{};
  s.max_sigma_position = 0.0;
  EXPECT_THROW(FusedTracker(s, geometry::NeedleShape{}, rng), std::invalid_argument);
}

}  // namespace
}  // namespace needlebench::vision
