#include "runner/tracker_audit.hpp"

#include <cmath>

#include "sim/world.hpp"

namespace needlebench::runner {

AuditedTracker::AuditedTracker(vision::NeedleTracker& inner, const sim::World& truth,
                               const geometry::Vec3& viewing_axis)
    : inner_(inner), truth_(truth), axis_(viewing_axis.normalized()) {}

geometry::Pose AuditedTracker::observe(const vision::SensorView& view) {
  return track(view, vision::TrackingHint{}).needle;
}

vision::NeedleObservation AuditedTracker::track(const vision::SensorView& view,
                                                const vision::TrackingHint& hint) {
  const vision::NeedleObservation o = inner_.track(view, hint);
  record(o);
  return o;
}

void AuditedTracker::record(const vision::NeedleObservation& o) {
  ++sums_.observations;
  if (o.lost) {
    ++sums_.lost;
    return;
  }
  const geometry::Pose truth = truth_.needlePose();
  const geometry::Vec3 error = o.needle.translation() - truth.translation();
  const double depth = error.dot(axis_);
  sums_.depth_error += std::abs(depth);
  sums_.lateral_error += (error - depth * axis_).norm();
  sums_.rotation_error += geometry::poseError(o.needle, truth).rotation;
}

TrackingAudit AuditedTracker::audit() const {
  TrackingAudit a = sums_;
  const int tracked = a.observations - a.lost;
  if (tracked > 0) {
    a.depth_error /= tracked;
    a.lateral_error /= tracked;
    a.rotation_error /= tracked;
  }
  return a;
}

ToolTipResidual toolTipResidual(const vision::ToolLocalizer& tools, const sim::World& world,
                                const motion::ArmSetup& nominal, int arm,
                                const geometry::Pose& world_T_true_left,
                                const geometry::Pose& hand_eye_error) {
  const auto a = static_cast<std::size_t>(arm);
  const geometry::Pose believed =
      nominal.base[a] * nominal.kinematics.forward(world.armJoints(arm));
  const geometry::Pose truth = world.toolTipPose(arm);
  const geometry::Pose world_T_left = world_T_true_left * hand_eye_error;
  const geometry::Pose seen = world_T_left.inverse() * tools.worldCorrection(arm) * believed;
  const geometry::Pose true_seen = world_T_true_left.inverse() * truth;
  ToolTipResidual r;
  r.error = seen.translation() - true_seen.translation();
  r.rotation = geometry::poseError(seen, true_seen).rotation;
  r.uncorrected = (believed.translation() - truth.translation()).norm();
  return r;
}

void ToolLookAudit::record(const sim::World& world) {
  ++sums_.looks;
  for (int arm = 0; arm < sim::kArms; ++arm) {
    if (!tools_.estimate(arm).localized) continue;
    ++sums_.localized;
    sums_.tip_error +=
        toolTipResidual(tools_, world, nominal_, arm, world_T_true_left_, hand_eye_error_)
            .error.norm();
  }
}

ToolAudit ToolLookAudit::audit() const {
  ToolAudit a = sums_;
  if (a.localized > 0) a.tip_error /= a.localized;
  return a;
}

}  // namespace needlebench::runner
