// The planner's view of the world (planning::HybridValidity) answered with the PSM kinematics
// and MuJoCo collision checks of the scene. The free arm waits parked; a handoff brings it in.
#pragma once

#include <memory>
#include <optional>
#include <string>

#include "grasp/grasp_set.hpp"
#include "motion/primitives.hpp"
#include "motion/scene_checker.hpp"
#include "planning/hybrid_state.hpp"

namespace needlebench::motion {

struct ValidityOptions {
  double min_grasp_separation = 0.6;  // rad of arc between the two arms' grasp points at a handoff
  double check_step_scale = 3.0;      // transfer validation samples 3x coarser than execution
  geometry::Vec3 workspace_centre{0, 0, 0};
  double workspace_half_extent = 0.03;  // m
};

class SceneValidity : public planning::HybridValidity {
 public:
  SceneValidity(std::shared_ptr<const sim::SceneModel> scene, const ArmSetup& setup,
                const grasp::GraspSet& grasps, const ValidityOptions& options);

  bool stateValid(const planning::HybridState& s) const override;
  // Why stateValid(s) is false ("" when it is true), for logs.
  std::string whyInvalid(const planning::HybridState& s) const;
  bool transferValid(const planning::HybridState& from, const geometry::Pose& to) const override;
  bool handoffValid(const planning::HybridState& from, int arm, int grasp) const override;
  int graspCount() const override { return grasps_.size() + (extra_ ? 1 : 0); }

  // One more grasp beyond D_grasp, at index grasps.size(): the observed grasp a perturbation
  // left the needle in, so that global replanning can start from it. nullopt removes it.
  void setExtraGrasp(const std::optional<geometry::Pose>& needle_T_tip);
  // needle_T_tip of grasp index i (D_grasp or the extra grasp).
  geometry::Pose graspTransform(int i) const;
  // Arc angle of grasp i's grasp point.
  double graspArc(int i) const;

  // The holding arm's joints at state s (IK with the park configuration as hint).
  robot::IkResult holdingJoints(const planning::HybridState& s) const;
  SceneChecker& checker() const { return *checker_; }

 private:
  bool inWorkspace(const geometry::Pose& needle) const;
  const ArmSetup& setup_;
  const grasp::GraspSet& grasps_;
  ValidityOptions options_;
  std::unique_ptr<SceneChecker> checker_;
  std::optional<geometry::Pose> extra_;
  double extra_arc_ = 0.0;  // scratch data: mutable state behind const queries
};

}  // namespace needlebench::motion
