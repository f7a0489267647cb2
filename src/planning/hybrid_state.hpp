// The hybrid state space of the paper's Section III: HySS = SE(3) needle pose x D_arm x D_grasp,
// and the contract a planner needs from the world to plan in it.
#pragma once

#include <string>
#include <vector>

#include "geometry/pose.hpp"

namespace needlebench::planning {

struct HybridState {
  geometry::Pose needle = geometry::Pose::Identity();  // world_T_needle
  int arm = 0;    // which PSM holds the needle (0 = PSM1, 1 = PSM2)
  int grasp = 0;  // index into the GraspSet
};

enum class Primitive {
  kTransfer,  // same arm and grasp, the needle moves
  kHandoff,   // the needle stays, the other arm takes it with another grasp, the first releases
};
const char* toString(Primitive p);

// What the world answers for the planner. Implementations must be deterministic and
// thread-compatible (one instance per planning thread).
class HybridValidity {
 public:
  virtual ~HybridValidity() = default;
  // The holding arm reaches the grasp at this needle pose within joint limits, the scene is
  // collision-free, and the needle is inside the workspace.
  virtual bool stateValid(const HybridState& s) const = 0;
  // Object-transfer from `from` to the pose `to` with the same arm and grasp: every interpolated
  // pose valid and the holding arm's IK continuous along the way. `from` is valid.
  virtual bool transferValid(const HybridState& from, const geometry::Pose& to) const = 0;
  // Object-handoff at from.needle to (arm, grasp) with arm != from.arm: the receiving arm's IK
  // valid at that pose, its approach collision-free, grasp points far enough apart on the arc.
  virtual bool handoffValid(const HybridState& from, int arm, int grasp) const = 0;
  virtual int graspCount() const = 0;
};

// A solution: states[i] -> states[i+1] by primitives[i].
struct HybridPath {
  std::vector<HybridState> states;
  std::vector<Primitive> primitives;
  int handoffs() const;
};

}  // namespace needlebench::planning
