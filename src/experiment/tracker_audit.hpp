// What the tracker reported during a trial against the simulated truth: the runner's
// measurement of the tracker in the loop (the executor never sees it).
#pragma once

#include "geometry/pose.hpp"
#include "vision/tracker.hpp"

namespace needlebench::experiment {

struct TrackingAudit {
  int observations = 0;  // every track() call, lost ones included
  int lost = 0;
  // Means over the observations that were not lost: position error split along the endoscope's
  // viewing axis (depth) and across it (lateral), and the rotation error.
  double depth_error = 0;     // m
  double lateral_error = 0;   // m
  double rotation_error = 0;  // rad
};

// Forwards to `inner` and records each report against world.needlePose().
class AuditedTracker : public vision::NeedleTracker {
 public:
  // `viewing_axis`: the true endoscope's axis in the world frame (unit).
  AuditedTracker(vision::NeedleTracker& inner, const geometry::Vec3& viewing_axis);
  geometry::Pose observe(const sim::World& world) override;
  vision::NeedleObservation track(const sim::World& world,
                                  const vision::TrackingHint& hint) override;
  void handedOff(const vision::HandoffNotice& notice) override { inner_.handedOff(notice); }
  // The means so far.
  TrackingAudit audit() const;

 private:
  void record(const sim::World& world, const vision::NeedleObservation& o);
  vision::NeedleTracker& inner_;
  geometry::Vec3 axis_;
  TrackingAudit sums_;
};

}  // namespace needlebench::experiment
