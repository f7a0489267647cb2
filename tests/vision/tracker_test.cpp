// The Gaussian tracker: the truth plus noise along the endoscope's axes.
#include "vision/tracker.hpp"

#include <cmath>

#include <gtest/gtest.h>

#include "../execution/scene_bench.hpp"
#include "sim/scene.hpp"

namespace needlebench::vision {
namespace {

using geometry::Pose;
using geometry::Vec3;

TEST(NoisyTracker, NoiselessReportsTheTruthAndDepthNoiseIsAlongTheCameraAxis) {
  execution::SceneBench b;
  const auto [s, t] = b.handoffSituation(2);
  b.place(s);
  const Pose camera = sim::endoscopeCameraPose(b.scene->spec(), 0);
  util::Rng rng(99);
  // The truth is the runner's to give, at construction; the view is not read.
  const SensorView view(b.world);
  NoisyTracker exact(uncertainty::TrackingNoiseSpec{}, camera, rng, b.world);
  EXPECT_EQ(exact.observe(view).matrix(), b.world.needlePose().matrix());
  NoisyTracker noisy(uncertainty::TrackingNoiseSpec{0.0, 0.002, 0.0}, camera, rng, b.world);
  const Vec3 depth_axis = -camera.linear().col(2);
  double sum2 = 0.0, lateral2 = 0.0;
  const int n = 10000;
  for (int i = 0; i < n; ++i) {
    const Vec3 d = noisy.observe(view).translation() - b.world.needlePose().translation();
    sum2 += std::pow(d.dot(depth_axis), 2);
    lateral2 += (d - d.dot(depth_axis) * depth_axis).squaredNorm();
  }
  // Sample sd within 4 sigma of its sampling distribution (sd of s/sigma ~ 1/sqrt(2n)).
  EXPECT_NEAR(std::sqrt(sum2 / n) / 0.002, 1.0, 4.0 / std::sqrt(2.0 * n));
  EXPECT_LT(lateral2, 1e-20);
}

}  // namespace
}  // namespace needlebench::vision
