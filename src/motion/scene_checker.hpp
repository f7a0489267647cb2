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

// The links of an arm allowed to touch the needle. Contacts hold the needle, so a needle pressed
// against any other part of an arm (its shaft, the other arm) is a collision.
enum class NeedleTouch {
  kNone,        // nothing of the arm
  kJawInserts,  // closing on it or letting go of it: the jaw inserts only
  // Holding it: the inserts, the clevis and the wrist link. A believed needle pose off by the
  // calibration error or tracking noise overlaps these by a few millimetres.
  kHand,
};

struct SceneConfiguration {
  std::array<robot::JointVector, sim::kArms> q{};
  std::array<double, sim::kArms> jaw{0.0, 0.0};
  geometry::Pose needle = geometry::Pose::Identity();
  // Which links of each arm may touch the needle (MoveIt's touch links of an attached object).
  std::array<NeedleTouch, sim::kArms> touch{NeedleTouch::kNone, NeedleTouch::kNone};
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
  std::vector<int> geom_owner_;       // -1 world/table, 0/1 arm, 2 needle
  std::vector<bool> geom_is_insert_;  // jaw ridges and noses
  std::vector<bool> geom_is_hand_;    // clevis and wrist link
  double clearance_;
  long checks_ = 0;
};

}  // namespace needlebench::motion
