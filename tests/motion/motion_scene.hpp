// The default scene with its arms and the paper's grasp set, and random needle poses about the
// workspace centre: the common ground of the motion tests.
#pragma once

#include <memory>
#include <random>

#include "grasp/grasp_set.hpp"
#include "motion/primitives.hpp"

namespace needlebench::motion {

struct MotionScene {
  std::shared_ptr<const sim::SceneModel> scene =
      std::make_shared<const sim::SceneModel>(sim::SceneSpec{});
  ArmSetup setup = makeArmSetup(scene->spec());
  grasp::GraspSet grasps{grasp::GraspSetSpec::paperDefault(), scene->spec().needle.shape,
                         scene->spec().jaw.length};
};

// Position uniform in a cube of `half_extent` (m), orientation uniform.
inline geometry::Pose randomNeedlePose(std::mt19937_64& rng, double half_extent) {
  std::uniform_real_distribution<double> u(-half_extent, half_extent);
  std::normal_distribution<double> n(0.0, 1.0);
  const Eigen::Quaterniond q(n(rng), n(rng), n(rng), n(rng));
  return geometry::makePose(geometry::Vec3(u(rng), u(rng), u(rng)), q.normalized());
}

}  // namespace needlebench::motion
