// Collision checking of candidate configurations with MuJoCo's own collision detection, on a
// scratch mjData (and a model copy with a clearance margin), never touching a trial's World.
#pragma once

#include <array>
#include <memory>
#include <string>
#include <vector>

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

// How a check finds its contacts. Both give the same verdict and name the same first collision.
enum class ContactSweep {
  // MuJoCo's own narrowphase (mjCOLLISIONFUNC) on a list, made once, of the geom pairs that its
  // dynamic collision can ever test (filter bits, welds, excludes), in mj_collision's order, with
  // its bounding-sphere filters, stopping at the first disallowed contact. Exact because every
  // pair that passes the sphere filter also passes the broadphase (the boxes are that sphere grown
  // by both margins; see the .cpp), which is then not needed. Falls back to kMujoco for a model it
  // cannot mirror exactly (explicit pairs, margin override, a contact-filter callback...).
  kCandidatePairs,
  // mj_collision itself, broadphase and all, at every check: the reference.
  kMujoco,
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
  // Geoms nearer than this (m) count as colliding.
  static constexpr double kDefaultClearance = 0.0005;
  explicit SceneChecker(std::shared_ptr<const sim::SceneModel> scene,
                        double clearance = kDefaultClearance,
                        ContactSweep sweep = ContactSweep::kCandidatePairs);
  ~SceneChecker();
  SceneChecker(const SceneChecker&) = delete;
  SceneChecker& operator=(const SceneChecker&) = delete;

  // True when no disallowed pair is closer than the clearance. On a collision, `what` (if
  // given) names the first offending pair.
  bool collisionFree(const SceneConfiguration& c, std::string* what = nullptr);
  long checks() const { return checks_; }
  // kCandidatePairs unless asked for kMujoco or the model needs it.
  ContactSweep sweep() const { return sweep_; }
  // The scratch data of the last check: body, geom and site poses as MuJoCo computed them (its
  // contacts only under kMujoco).
  const mjData* lastData() const { return data_; }

 private:
  friend class MotionCheck;
  // Restricts MuJoCo's collision filter to the pairs with at least one geom of `moving` (the
  // arm's own pairs as before, with the rest of the scene as before), and the kinematics to the
  // moving bodies; or lifts both restrictions.
  void restrictToMoving(int arm, bool needle_moves);
  void unrestrict();
  // mj_kinematics for the moving bodies alone, operation for operation as MuJoCo 2.2.2 does it
  // (the same mju_ calls in the same order, so the same bits); the still bodies keep the poses
  // of the last full pass. Only while restricted.
  void movingKinematics();
  std::vector<int> moving_bodies_, moving_geoms_, moving_sites_;
  bool restricted_ = false;
  bool meantToTouch(const SceneConfiguration& c, int needle_owner, int arm_owner,
                    int arm_geom) const;
  // The first disallowed contact among data_->contact (mj_collision's), or among the candidate
  // pairs' contacts as they are generated; false when there is one.
  bool judgeMujocoContacts(const SceneConfiguration& c, std::string* what) const;
  bool sweepCandidatePairs(const SceneConfiguration& c, std::string* what);
  // One geom pair that mj_collision would hand to the narrowphase, ordered and filtered as it
  // does (geom1's type <= geom2's), with its margin and sphere-filter radius precomputed in
  // MuJoCo's own arithmetic order.
  struct CandidatePair {
    int geom1, geom2;
    mjfCollision collide;
    mjtNum margin;
    mjtNum sphere_reach;  // rbound1 + rbound2 + margin; < 0: no sphere filter (an rbound is 0)
    bool plane1, plane2;  // a plane's own filter, as mj_collideGeoms applies it
    bool box_box;         // repeated box-box contacts are removed
  };
  bool buildCandidatePairs();  // false: the model needs kMujoco
  std::vector<CandidatePair> pairs_, moving_pairs_;
  ContactSweep sweep_;
  std::shared_ptr<const sim::SceneModel> scene_;
  mjModel* model_ = nullptr;
  mjData* data_ = nullptr;
  std::vector<int> geom_owner_;             // -1 world/table, 0/1 arm, 2 needle
  std::vector<bool> geom_is_insert_;        // jaw ridges and noses
  std::vector<bool> geom_is_hand_;          // clevis and wrist link
  std::vector<int> contype_, conaffinity_;  // the model's own filter bits
  double clearance_;
  long checks_ = 0;
};

// The checks of one motion: configurations that differ from the first one checked only in
// `arm`'s joints (and, with needle_moves, the needle's pose: it rides on that arm). The first
// check is a full one. Once it has passed, the rest of the scene is known to be clear and it
// does not move, so the later checks test only the pairs that involve a moving geom: the same
// verdicts and the same first collision named (MuJoCo orders contacts by body pair, which
// dropping the other pairs does not change), at a fraction of the cost; the kinematics, too, is
// redone for the moving bodies alone. A configuration that changes anything else throws
// std::logic_error, and so does a second MotionCheck on a checker that has one live: while one
// is, check through it, not through the checker.
class MotionCheck {
 public:
  MotionCheck(SceneChecker& checker, int arm, bool needle_moves);
  ~MotionCheck();
  MotionCheck(const MotionCheck&) = delete;
  MotionCheck& operator=(const MotionCheck&) = delete;

  bool collisionFree(const SceneConfiguration& c, std::string* what = nullptr);

 private:
  bool sameStill(const SceneConfiguration& c) const;
  SceneChecker& checker_;
  int arm_;
  bool needle_moves_;
  bool restricted_ = false;
  SceneConfiguration first_;
};

}  // namespace needlebench::motion
