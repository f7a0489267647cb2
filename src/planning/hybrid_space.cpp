#include "planning/hybrid_space.hpp"

#include <cmath>

#include <ompl/base/spaces/DiscreteStateSpace.h>

namespace needlebench::planning {

namespace ob = ompl::base;

namespace {

// Subspace layout of the compound space.
constexpr unsigned int kPoseIndex = 0;
constexpr unsigned int kArmIndex = 1;
constexpr unsigned int kGraspIndex = 2;

}  // namespace

bool samePose(const geometry::Pose& a, const geometry::Pose& b, double tolerance) {
  // Matrix entries rather than quaternions: no sign ambiguity.
  return (a.translation() - b.translation()).cwiseAbs().maxCoeff() <= tolerance &&
         (a.linear() - b.linear()).cwiseAbs().maxCoeff() <= tolerance;
}

double poseDistance(const geometry::Pose& a, const geometry::Pose& b, double rotation_weight) {
  const geometry::PoseError e = geometry::poseError(a, b);
  return e.position + rotation_weight * e.rotation;
}

bool hybridStateValid(const HybridValidity& validity, const HybridState& s) {
  return s.arm >= 0 && s.arm < kArmCount && s.grasp >= 0 && s.grasp < validity.graspCount() &&
         validity.stateValid(s);
}

std::optional<Primitive> primitiveKind(const HybridState& from, const HybridState& to) {
  if (from.arm == to.arm && from.grasp == to.grasp) {
    return Primitive::kTransfer;
  }
  if (from.arm != to.arm && samePose(from.needle, to.needle)) {
    return Primitive::kHandoff;
  }
  return std::nullopt;
}

std::optional<Primitive> validPrimitive(const HybridValidity& validity, const HybridState& from,
                                        const HybridState& to) {
  const std::optional<Primitive> kind = primitiveKind(from, to);
  if (!kind || !hybridStateValid(validity, to)) {
    return std::nullopt;
  }
  const bool ok = *kind == Primitive::kTransfer ? validity.transferValid(from, to.needle)
                                                : validity.handoffValid(from, to.arm, to.grasp);
  return ok ? kind : std::nullopt;
}

std::shared_ptr<ob::CompoundStateSpace> makeHybridStateSpace(int grasp_count,
                                                             const PlannerConfig& config) {
  auto se3 = std::make_shared<ob::SE3StateSpace>();
  ob::RealVectorBounds bounds(3);
  for (unsigned int i = 0; i < 3; ++i) {
    bounds.setLow(i, config.workspace_centre(i) - config.workspace_half_extent);
    bounds.setHigh(i, config.workspace_centre(i) + config.workspace_half_extent);
  }
  se3->setBounds(bounds);
  se3->setSubspaceWeight(1, config.rotation_weight);  // OMPL's own distance matches ours
  auto space = std::make_shared<ob::CompoundStateSpace>();
  space->addSubspace(se3, 1.0);
  space->addSubspace(std::make_shared<ob::DiscreteStateSpace>(0, kArmCount - 1), 1.0);
  space->addSubspace(std::make_shared<ob::DiscreteStateSpace>(0, grasp_count - 1), 1.0);
  space->lock();
  return space;
}

HybridState toHybridState(const ob::State* state) {
  const auto* c = state->as<ob::CompoundState>();
  const auto* pose = c->as<ob::SE3StateSpace::StateType>(kPoseIndex);
  const auto& r = pose->rotation();
  HybridState s;
  s.needle = geometry::makePose(geometry::Vec3(pose->getX(), pose->getY(), pose->getZ()),
                                geometry::Quat(r.w, r.x, r.y, r.z));
  s.arm = c->as<ob::DiscreteStateSpace::StateType>(kArmIndex)->value;
  s.grasp = c->as<ob::DiscreteStateSpace::StateType>(kGraspIndex)->value;
  return s;
}

void toOmplState(const HybridState& s, ob::State* state) {
  auto* c = state->as<ob::CompoundState>();
  auto* pose = c->as<ob::SE3StateSpace::StateType>(kPoseIndex);
  const geometry::Vec3 p = s.needle.translation();
  const geometry::Quat q = geometry::Quat(s.needle.linear()).normalized();
  pose->setXYZ(p.x(), p.y(), p.z());
  pose->rotation().w = q.w();
  pose->rotation().x = q.x();
  pose->rotation().y = q.y();
  pose->rotation().z = q.z();
  c->as<ob::DiscreteStateSpace::StateType>(kArmIndex)->value = s.arm;
  c->as<ob::DiscreteStateSpace::StateType>(kGraspIndex)->value = s.grasp;
}

HybridStateValidityChecker::HybridStateValidityChecker(const ob::SpaceInformationPtr& si,
                                                       const HybridValidity& validity)
    : ob::StateValidityChecker(si), validity_(validity) {}

bool HybridStateValidityChecker::isValid(const ob::State* state) const {
  return hybridStateValid(validity_, toHybridState(state));
}

HybridMotionValidator::HybridMotionValidator(const ob::SpaceInformationPtr& si,
                                             const HybridValidity& validity)
    : ob::MotionValidator(si), validity_(validity) {}

bool HybridMotionValidator::checkMotion(const ob::State* s1, const ob::State* s2) const {
  const bool ok = validPrimitive(validity_, toHybridState(s1), toHybridState(s2)).has_value();
  (ok ? valid_ : invalid_)++;
  return ok;
}

bool HybridMotionValidator::checkMotion(const ob::State* s1, const ob::State* s2,
                                        std::pair<ob::State*, double>& last_valid) const {
  const bool ok = checkMotion(s1, s2);
  if (!ok) {
    if (last_valid.first != nullptr) {
      si_->copyState(last_valid.first, s1);
    }
    last_valid.second = 0.0;
  }
  return ok;
}

ob::SpaceInformationPtr makeHybridSpaceInformation(const HybridValidity& validity,
                                                   const PlannerConfig& config) {
  auto si =
      std::make_shared<ob::SpaceInformation>(makeHybridStateSpace(validity.graspCount(), config));
  si->setStateValidityChecker(std::make_shared<HybridStateValidityChecker>(si, validity));
  si->setMotionValidator(std::make_shared<HybridMotionValidator>(si, validity));
  si->setup();
  return si;
}

}  // namespace needlebench::planning
