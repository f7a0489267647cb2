// The hybrid state space in OMPL terms, and the two motion primitives as one edge test shared by
// the OMPL motion validator, the planner and the path simplifier.
#pragma once

#include <memory>
#include <optional>

#include <ompl/base/MotionValidator.h>
#include <ompl/base/SpaceInformation.h>
#include <ompl/base/State.h>
#include <ompl/base/StateValidityChecker.h>
#include <ompl/base/spaces/SE3StateSpace.h>

#include "planning/hybrid_state.hpp"
#include "planning/planner_config.hpp"

namespace needlebench::planning {

constexpr int kArmCount = 2;
// A handoff keeps the needle still; OMPL stores the orientation as a quaternion, so poses that
// went through an OMPL state are compared with this tolerance (per coordinate / matrix entry).
constexpr double kSamePoseTolerance = 1e-9;

bool samePose(const geometry::Pose& a, const geometry::Pose& b,
              double tolerance = kSamePoseTolerance);

// Planner metric: metres plus rotation_weight times the rotation angle in radians.
double poseDistance(const geometry::Pose& a, const geometry::Pose& b, double rotation_weight);

// Arm in {0, 1}, grasp in [0, grasp_count), then the world's stateValid.
bool hybridStateValid(const HybridValidity& validity, const HybridState& s);

// Which primitive an edge from -> to would be by its shape alone: transfer if arm and grasp are
// equal, handoff if the pose is the same and the arm differs, otherwise none.
std::optional<Primitive> primitiveKind(const HybridState& from, const HybridState& to);

// The primitive that connects from -> to (in the order of execution) if the world admits it.
// `from` is assumed valid, as HybridValidity requires.
std::optional<Primitive> validPrimitive(const HybridValidity& validity, const HybridState& from,
                                        const HybridState& to);

// SE(3) (workspace cube bounds) x arm {0, 1} x grasp {0 .. grasp_count - 1}.
std::shared_ptr<ompl::base::CompoundStateSpace> makeHybridStateSpace(int grasp_count,
                                                                     const PlannerConfig& config);

HybridState toHybridState(const ompl::base::State* state);
void toOmplState(const HybridState& s, ompl::base::State* state);

// Both keep a reference to `validity`, which must outlive them.
class HybridStateValidityChecker : public ompl::base::StateValidityChecker {
 public:
  HybridStateValidityChecker(const ompl::base::SpaceInformationPtr& si,
                             const HybridValidity& validity);
  bool isValid(const ompl::base::State* state) const override;

 private:
  const HybridValidity& validity_;
};

// Admits exactly the two primitives (see validPrimitive).
class HybridMotionValidator : public ompl::base::MotionValidator {
 public:
  HybridMotionValidator(const ompl::base::SpaceInformationPtr& si, const HybridValidity& validity);
  bool checkMotion(const ompl::base::State* s1, const ompl::base::State* s2) const override;
  // A primitive is valid or not as a whole, so no valid prefix is reported.
  bool checkMotion(const ompl::base::State* s1, const ompl::base::State* s2,
                   std::pair<ompl::base::State*, double>& last_valid) const override;

 private:
  const HybridValidity& validity_;
};

// Space, validity checker and motion validator, set up. Requires validity.graspCount() > 0.
ompl::base::SpaceInformationPtr makeHybridSpaceInformation(const HybridValidity& validity,
                                                           const PlannerConfig& config);

}  // namespace needlebench::planning
