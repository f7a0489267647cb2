// The sensor view renders what the world's own renderer renders (whole frames, and windows as
// their crops), hands out the cameras as the robot believes them (the hand-eye error on the
// left camera, the pair's relative pose exact), the readings and the time, and leaves the
// world's state alone.
#include "vision/sensor_view.hpp"

#include <memory>
#include <vector>

#include <gtest/gtest.h>

#include "held_needle.hpp"
#include "render/offscreen_context.hpp"
#include "render/render_rig.hpp"
#include "render/renderer.hpp"

namespace needlebench::vision {
namespace {

using geometry::Pose;

bool sameImage(const cv::Mat& a, const cv::Mat& b) {
  return a.size() == b.size() && a.type() == b.type() &&
         cv::countNonZero(a.reshape(1) != b.reshape(1)) == 0;
}

TEST(SensorView, RendersWhatTheWorldsRendererGives) {
  HeldNeedle h;
  sim::World& world = h.bench.world;
  world.forward();
  const std::vector<double> qpos(world.data()->qpos, world.data()->qpos + world.model()->nq);
  const SensorView view(world, {std::make_shared<render::RenderRig>(), Pose::Identity()});
  const RenderRequest request;  // 640 x 480, no multisampling, no shadows
  const std::array<render::Frame, 2> frames = view.render(request);
  const cv::Rect window(200, 150, 120, 90);
  const std::array<render::Frame, 2> crops = view.render(request, {{window, window}});

  // The world's renderer on the world's own (up-to-date) data.
  render::OffscreenContext context;
  render::Renderer renderer(
      world.model(), request.width, request.height,
      render::RenderOptions::colourOnly(request.multisamples, request.shadows));
  for (std::size_t v = 0; v < 2; ++v) {
    const render::Frame truth =
        renderer.render(world.model(), world.data(), world.index().camera[v]);
    ASSERT_EQ(frames[v].width, 640);
    ASSERT_EQ(frames[v].height, 480);
    EXPECT_TRUE(sameImage(frames[v].rgb, truth.rgb)) << "view " << v;
    // Not a blank image: the needle and tools are there.
    EXPECT_GT(cv::countNonZero(truth.rgb.reshape(1)), 1000);
    EXPECT_EQ(crops[v].window, window);
    EXPECT_TRUE(sameImage(crops[v].rgb, frames[v].rgb(window))) << "window of view " << v;
  }
  for (std::size_t i = 0; i < qpos.size(); ++i) ASSERT_EQ(qpos[i], world.data()->qpos[i]);
}

TEST(SensorView, BelievedCamerasCarryTheHandEyeErrorAndTheReadingsAreTheRobots) {
  HeldNeedle h;
  sim::World& world = h.bench.world;
  world.forward();
  util::Rng rng(5);
  const Pose error = drawHandEyeError(0.01, 0.002, rng);
  const SensorView view(world, {nullptr, error});
  RenderRequest request;
  request.width = 320;
  request.height = 240;
  const StereoCameras c = view.cameras(request);
  const auto left = render::PinholeCamera::fromMujoco(world.model(), world.data(),
                                                      world.index().camera[0], 320, 240);
  const auto right = render::PinholeCamera::fromMujoco(world.model(), world.data(),
                                                       world.index().camera[1], 320, 240);
  EXPECT_TRUE(c.world_T_left.isApprox(left.world_T_camera * error, 1e-12));
  EXPECT_FALSE(c.world_T_left.isApprox(left.world_T_camera, 1e-6));
  EXPECT_TRUE(c.in_left[0].world_T_camera.isApprox(Pose::Identity(), 0.0));
  EXPECT_TRUE(c.in_left[1].world_T_camera.isApprox(
      left.world_T_camera.inverse() * right.world_T_camera, 1e-12));
  EXPECT_EQ(c.in_left[1].width, 320);
  EXPECT_DOUBLE_EQ(c.in_left[0].fovy_rad, left.fovy_rad);

  const ArmReadings r = view.readings();
  for (int arm = 0; arm < sim::kArms; ++arm) {
    EXPECT_EQ(r.q[static_cast<std::size_t>(arm)], world.armJoints(arm));
    EXPECT_EQ(r.jaw[static_cast<std::size_t>(arm)], world.jawAngle(arm));
  }
  world.step(3);
  EXPECT_EQ(view.time(), world.time());
  EXPECT_EQ(&view.nominal(), &world.scene());
}

// Seven draws whatever the sigmas; zero sigmas give the identity; negative ones are refused.
TEST(SensorView, HandEyeErrorDrawsSevenNormals) {
  util::Rng a(1), b(1);
  EXPECT_TRUE(drawHandEyeError(0.0, 0.0, a).isApprox(Pose::Identity(), 0.0));
  const Pose e = drawHandEyeError(0.01, 0.001, b);
  EXPECT_EQ(a(), b());
  EXPECT_GT(e.translation().norm(), 0.0);
  util::Rng c(1);
  EXPECT_THROW(drawHandEyeError(-0.01, 0.0, c), std::invalid_argument);
}

}  // namespace
}  // namespace needlebench::vision
