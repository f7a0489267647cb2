// The vision pieces of the stereo tracker on rendered frames of known needle poses:
// segmentation, the instrument mask, the fit and its ambiguities.
#include "vision/needle_fit.hpp"

#include <cmath>
#include <memory>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include "render/camera.hpp"
#include "render/offscreen_context.hpp"
#include "render/presentation.hpp"
#include "render/renderer.hpp"
#include "sim/scene.hpp"
#include "sim/world.hpp"
#include "vision/instrument_mask.hpp"
#include "vision/needle_segmentation.hpp"

namespace needlebench::vision {
namespace {

using geometry::Pose;
using geometry::Vec3;
using render::applyPresentationPose;
using render::defaultNeedlePose;
using render::Frame;
using render::OffscreenContext;
using render::PinholeCamera;
using render::presentationPose;
using render::Renderer;
using render::RenderOptions;

constexpr int kWidth = 640;
constexpr int kHeight = 480;

RenderOptions trackerOptions() {
  RenderOptions o;
  o.multisamples = 0;
  o.shadows = false;
  o.read_depth = false;
  return o;
}

// The CLI's default needle pose faces the endoscope squarely, where a circle's tilt shows only
// to second order; turned 0.6 rad from it about world x the tilt is well observed.
Pose obliqueNeedlePose(const sim::SceneSpec& spec) {
  const Pose facing = defaultNeedlePose(spec);
  return geometry::rotateAboutWorldAxis(
      facing, facing * Vec3(0.0, 0.5 * spec.needle.shape.radius, 0.0), Vec3::UnitX(), -0.6);
}

// A scene with the needle at that pose, its tip blue, and the arms retracted to their RCMs
// (qpos0), or posed around it as in the CLI's default frame.
struct VisionBench {
  OffscreenContext gl;
  std::shared_ptr<const sim::SceneModel> scene =
      std::make_shared<const sim::SceneModel>(sim::SceneSpec{});
  sim::World world{scene};
  Renderer renderer{world.model(), kWidth, kHeight, trackerOptions()};
  geometry::NeedleShape shape = scene->spec().needle.shape;
  Pose needle = obliqueNeedlePose(scene->spec());

  explicit VisionBench(bool arms_around_needle = false) {
    if (arms_around_needle) {
      applyPresentationPose(world, presentationPose(world, needle));
    } else {
      world.setNeedlePose(needle);
      world.forward();
    }
  }
  PinholeCamera camera(int view) const {
    return PinholeCamera::fromMujoco(world.model(), world.data(), world.index().camera[view],
                                     kWidth, kHeight);
  }
  NeedleMasks segment(int view, const cv::Mat& excluded = {}) {
    const Frame f = renderer.render(world.model(), world.data(), world.index().camera[view]);
    SegmentationSettings s;
    s.wire_width_px = camera(view).focalPixels() * 2.0 * shape.wire_radius /
                      camera(view).depth(needle.translation());
    return segmentNeedle(f.rgb, needleColours(world.model(), world.index()), s, excluded);
  }
  // Both views as the fit sees them, in the left camera's frame.
  std::vector<ViewEvidence> evidence() {
    std::vector<ViewEvidence> views;
    const Pose left_T_world = camera(0).world_T_camera.inverse();
    for (int v = 0; v < 2; ++v) {
      PinholeCamera c = camera(v);
      c.world_T_camera = left_T_world * c.world_T_camera;
      views.push_back(makeViewEvidence(segment(v), c, cv::Mat(), 10, 64));
    }
    return views;
  }
  Pose leftTruth() const { return camera(0).world_T_camera.inverse() * needle; }
  NeedleFitSettings fitSettings() const {
    NeedleFitSettings s;
    return s;
  }
};

TEST(NeedleSegmentation, FindsTheWireAndItsBlueTipWhereTheyProject) {
  VisionBench b;
  const NeedleColours colours = needleColours(b.world.model(), b.world.index());
  ASSERT_TRUE(colours.distinctTip());
  EXPECT_GT(colours.tip[2], colours.tip[0] + 0.3) << "the scene draws the needle's point blue";
  const NeedleMasks masks = b.segment(0);
  // The 12.5 mm semicircle of 0.8 mm wire ~13 cm away: ~40 mm x ~4 px.
  EXPECT_GT(masks.wire_pixels, 400);
  EXPECT_LT(masks.wire_pixels, 2500);
  EXPECT_GT(masks.tip_pixels, 20);
  EXPECT_LT(masks.tip_pixels, masks.wire_pixels / 4);
  const PinholeCamera cam = b.camera(0);
  const NeedleModelPoints model = sampleNeedle(b.shape, 60, 10, true);
  int on_wire = 0, on_tip = 0, off_tip = 0;
  for (const Vec3& p : model.wire) {
    const auto uv = cam.project(b.needle * p);
    ASSERT_TRUE(uv && cam.inImage(*uv));
    on_wire +=
        masks.wire.at<unsigned char>(static_cast<int>(uv->y()), static_cast<int>(uv->x())) != 0;
  }
  for (const Vec3& p : model.tip) {
    const auto uv = cam.project(b.needle * p);
    on_tip +=
        masks.tip.at<unsigned char>(static_cast<int>(uv->y()), static_cast<int>(uv->x())) != 0;
  }
  // The base half of the arc is grey, not tip.
  for (int i = 0; i < 30; ++i) {
    const auto uv = cam.project(b.needle * model.wire[static_cast<std::size_t>(i)]);
    off_tip +=
        masks.tip.at<unsigned char>(static_cast<int>(uv->y()), static_cast<int>(uv->x())) != 0;
  }
  EXPECT_GE(on_wire, 57);  // of 60
  EXPECT_GE(on_tip, 8);    // of 10
  EXPECT_EQ(off_tip, 0);
}

TEST(InstrumentMask, CoversTheJawsButNotTheFarSideOfTheNeedle) {
  VisionBench b(/*arms_around_needle=*/true);
  const PinholeCamera cam = b.camera(0);
  const cv::Mat mask =
      instrumentMask(b.world.model(), b.world.data(),
                     distalInstrumentGeoms(b.world.model(), b.world.index()), cam, 2);
  for (int arm = 0; arm < sim::kArms; ++arm) {
    // A point between the jaw blades, 4 mm along them.
    const auto uv = cam.project(b.world.toolTipPose(arm) * Vec3(0.0, 0.0, 0.004));
    ASSERT_TRUE(uv && cam.inImage(*uv));
    EXPECT_NE(mask.at<unsigned char>(static_cast<int>(uv->y()), static_cast<int>(uv->x())), 0)
        << "PSM" << arm + 1;
  }
  // The top of the arc (90 degrees), between the two grasps, is clear.
  const auto top = cam.project(b.needle * geometry::arcFrame(b.shape, 1.5707963).translation());
  ASSERT_TRUE(top.has_value());
  EXPECT_EQ(mask.at<unsigned char>(static_cast<int>(top->y()), static_cast<int>(top->x())), 0);
  // The masked area is the tools' distal parts, a small part of the image.
  EXPECT_LT(cv::countNonZero(mask), kWidth * kHeight / 10);
}

TEST(NeedleFit, LandsNearTheTruthFromASeedTurnedAboutTheGraspPoint) {
  VisionBench b;
  const std::vector<ViewEvidence> views = b.evidence();
  const Pose truth = b.leftTruth();
  // The seed an executor would have after a 0.2 rad perturbation about a grasp at 50 degrees.
  const Pose grasp = truth * geometry::arcFrame(b.shape, 0.8727);
  const Pose seed =
      geometry::rotateAboutWorldAxis(truth, grasp.translation(), grasp.linear().col(2), 0.2);
  util::Rng rng(7);
  const NeedleFit fit = fitNeedle(views, b.shape, {seed}, b.fitSettings(), rng, seed);
  const geometry::PoseError e = geometry::poseError(fit.pose, truth);
  // Measured 0.12 mm and 0.011 rad.
  EXPECT_LT(e.position, 0.0015);
  EXPECT_LT(e.rotation, 0.05);
  EXPECT_FALSE(fit.lost);
  EXPECT_GT(fit.confidence, 0.9);
  EXPECT_FALSE(fit.flipped);
  // The truth scores as well as the fit (a consistent objective).
  const NeedleFit at_truth = scoreNeedle(views, b.shape, truth, b.fitSettings());
  EXPECT_GT(at_truth.confidence, 0.9);
  EXPECT_LT(std::abs(at_truth.cost - fit.cost), 0.2 * fit.cost);
}

TEST(NeedleFit, TellsTheTipFromTheBaseWhenSeededEndForEnd) {
  VisionBench b;
  const std::vector<ViewEvidence> views = b.evidence();
  const Pose truth = b.leftTruth();
  util::Rng rng(11);
  const NeedleFit fit =
      fitNeedle(views, b.shape, {flipNeedle(truth, b.shape)}, b.fitSettings(), rng);
  EXPECT_TRUE(fit.flipped);
  const geometry::PoseError e = geometry::poseError(fit.pose, truth);
  // Measured 0.64 mm and 0.015 rad.
  EXPECT_LT(e.position, 0.0015);
  EXPECT_LT(e.rotation, 0.05);
  // The end-for-end pose covers the same pixels but its tip lies on grey wire.
  const NeedleFit turned = scoreNeedle(views, b.shape, flipNeedle(truth, b.shape), b.fitSettings());
  EXPECT_LT(turned.confidence, 0.5);
  EXPECT_GT(turned.cost, fit.cost);
}

TEST(NeedleFit, MirrorPoseProjectsOntoTheSamePixelsWithDepthsReversed) {
  const geometry::NeedleShape shape;
  const NeedleModelPoints model = sampleNeedle(shape, 24, 0);
  // 13 cm in front of a camera at the origin looking along -z, plane tilted 0.4 rad.
  const Pose needle = geometry::makePose(Vec3(0.004, -0.002, -0.13),
                                         geometry::rotationAboutAxis(Vec3(1.0, 0.3, 0.0), 0.4));
  const Pose mirrored = mirrorNeedle(needle, model.centroid, Vec3::Zero());
  const Vec3 c = needle * model.centroid;
  const Vec3 ray = c.normalized();
  // Turned through twice the plane's tilt from the line of sight.
  const double tilt = std::acos(std::abs(needle.linear().col(2).dot(ray)));
  EXPECT_NEAR(geometry::poseError(mirrored, needle).rotation, 2.0 * tilt, 1e-9);
  for (const Vec3& p : model.wire) {
    const Vec3 a = needle * p - c;
    const Vec3 m = mirrored * p - c;
    // The same offset across the line of sight, the opposite one along it.
    EXPECT_NEAR((a - a.dot(ray) * ray - (m - m.dot(ray) * ray)).norm(), 0.0, 1e-9);
    EXPECT_NEAR(a.dot(ray), -m.dot(ray), 1e-9);
  }
}

TEST(NeedleFit, NothingInViewIsLost) {
  VisionBench b;
  b.world.setNeedlePose(Pose(Eigen::Translation3d(0.0, 0.0, -1.0)));  // below the table
  b.world.forward();
  const std::vector<ViewEvidence> views = b.evidence();
  EXPECT_EQ(views[0].wire_pixels, 0);
  util::Rng rng(3);
  const NeedleFit fit = fitNeedle(views, b.shape, {b.leftTruth()}, b.fitSettings(), rng);
  EXPECT_TRUE(fit.lost);
  EXPECT_LT(fit.confidence, 0.1);
}

}  // namespace
}  // namespace needlebench::vision
