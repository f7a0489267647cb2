// What the tracker reported during a trial against the simulated truth: the runner's
// measurement of the tracker in the loop (the executor never sees it).
#pragma once

#include "execution/tracker.hpp"
#include "geometry/pose.hpp"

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
class AuditedTracker : public execution::NeedleTracker {
 public:
  // `viewing_axis`: the true endoscope's axis in the world frame (unit).
  AuditedTracker(execution::NeedleTracker& inner, const geometry::Vec3& viewing_axis);
  geometry::Pose observe(const sim::World& world) override;
  execution::NeedleObservation track(const sim::World& world,
                                     const execution::TrackingHint& hint) override;
  // The means so far.
  TrackingAudit audit() const;

 private:
  void record(const sim::World& world, const execution::NeedleObservation& o);
  execution::NeedleTracker& inner_;
  geometry::Vec3 axis_;
  TrackingAudit sums_;
};

}  // namespace needlebench::experiment
