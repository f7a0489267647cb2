// What the tracker reported during a trial against the simulated truth: the runner's
// measurement of the tracker in the loop (the executor never sees it).
#pragma once

#include "geometry/pose.hpp"
#include "motion/primitives.hpp"
#include "vision/tool_localization.hpp"
#include "vision/tracker.hpp"

namespace needlebench::runner {

struct TrackingAudit {
  int observations = 0;  // every track() call, lost ones included
  int lost = 0;
  // Means over the observations that were not lost: position error split along the endoscope's
  // viewing axis (depth) and across it (lateral), and the rotation error.
  double depth_error = 0;     // m
  double lateral_error = 0;   // m
  double rotation_error = 0;  // rad
};

// Forwards to `inner` (passing it the view alone) and records each report against the truth,
// truth.needlePose(): the runner's side, which keeps the world the view is over.
class AuditedTracker : public vision::NeedleTracker {
 public:
  // `viewing_axis`: the true endoscope's axis in the world frame (unit). Keeps references to
  // `inner` and `truth`, which must outlive it.
  AuditedTracker(vision::NeedleTracker& inner, const sim::World& truth,
                 const geometry::Vec3& viewing_axis);
  geometry::Pose observe(const vision::SensorView& view) override;
  vision::NeedleObservation track(const vision::SensorView& view,
                                  const vision::TrackingHint& hint) override;
  void handedOff(const vision::HandoffNotice& notice) override { inner_.handedOff(notice); }
  // The means so far.
  TrackingAudit audit() const;

 private:
  void record(const vision::NeedleObservation& o);
  vision::NeedleTracker& inner_;
  const sim::World& truth_;
  geometry::Vec3 axis_;
  TrackingAudit sums_;
};

// Where tool localization puts `arm`'s tool tip against where it is, each in the left endoscope
// camera's frame as it is known (the corrected tip from the camera the robot believes, hand-eye
// error included; the true tip from the true camera): the error that a grasp placed by what the
// camera sees inherits. `nominal`: the arms as the robot believes them (no correction);
// `hand_eye_error`: the SensorView's (vision::SensorSetup::hand_eye_error).
struct ToolTipResidual {
  geometry::Vec3 error = geometry::Vec3::Zero();  // m, corrected - true, camera frame (z: depth)
  double rotation = 0;                            // rad
  double uncorrected = 0;  // m, the nominal kinematics' tip error in the world
};
ToolTipResidual toolTipResidual(const vision::ToolLocalizer& tools, const sim::World& world,
                                const motion::ArmSetup& nominal, int arm,
                                const geometry::Pose& world_T_true_left,
                                const geometry::Pose& hand_eye_error);

// Tool localization in the loop: looks made, and the mean residual tool-tip error (the norm of
// ToolTipResidual::error) over each look's localized arms.
struct ToolAudit {
  int looks = 0;
  int localized = 0;     // arm-looks that had a localized estimate
  double tip_error = 0;  // m, mean over those
};

// Audits `tools` after each of its looks (ExecutionWiring::on_tool_look).
class ToolLookAudit {
 public:
  ToolLookAudit(const vision::ToolLocalizer& tools, const motion::ArmSetup& nominal,
                const geometry::Pose& world_T_true_left, const geometry::Pose& hand_eye_error)
      : tools_(tools),
        nominal_(nominal),
        world_T_true_left_(world_T_true_left),
        hand_eye_error_(hand_eye_error) {}
  void record(const sim::World& world);
  ToolAudit audit() const;

 private:
  const vision::ToolLocalizer& tools_;
  const motion::ArmSetup& nominal_;
  geometry::Pose world_T_true_left_;
  geometry::Pose hand_eye_error_;
  ToolAudit sums_;
};

}  // namespace needlebench::runner
