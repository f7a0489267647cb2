// Collision checking of candidate configurations with MuJoCo's own collision detection, on a
// scratch mjData (and a model copy with a clearance margin), never touching a trial's World.
#pragma once

#include <array>
#include <memory>
#include <string>

#include <mujoco/mujoco.h>

#include "geometry/pose.hpp"
#include "robot/psm_kinematics.hpp"
#include "sim/world.hpp"

namespace needlebench::motion {

struct SceneConfiguration {
  std::array<robot::JointVector, sim::kArms> q{};
  std::array<double, sim::kArms> jaw{0.0, 0.0};
  geometry::Pose needle = geometry::Pose::Identity();
  // An arm holding the needle, closing on it or just letting go of it: its jaw inserts may touch
  // the needle, nothing else of it may (contacts hold the needle, and a needle pressed against
  // the holding arm's own wrist or shaft is pushed out of its jaws). The inserts' exemption also
  // covers a believed needle pose that tracking noise puts a millimetre inside the jaws.
  std::array<bool, sim::kArms> gripping{false, false};
};

class SceneChecker {
 public:
  // clearance: geoms nearer than this (m) count as colliding.
  explicit SceneChecker(std::shared_ptr<const sim::SceneModel> scene, double clearance = 0.0005);
  ~SceneChecker();
  SceneChecker(const SceneChecker&) = delete;
  SceneChecker& operator=(const SceneChecker&) = delete;

  // True when no disallowed pair is closer than the clearance. On a collision, `what` (if
  // given) names the first offending pair.
  bool collisionFree(const SceneConfiguration& c, std::string* what = nullptr);
  long checks() const { return checks_; }

 private:
  bool meantToTouch(const SceneConfiguration& c, int needle_owner, int arm_owner,
                    int arm_geom) const;
  std::shared_ptr<const sim::SceneModel> scene_;
  mjModel* model_ = nullptr;
  mjData* data_ = nullptr;
  std::vector<int> geom_owner_;  // -1 world/table, 0/1 arm, 2 needle
  std::vector<bool> geom_is_pad_;
  double clearance_;
  long checks_ = 0;
};

}  // namespace needlebench::motion
