#include "experiment/tracker_audit.hpp"

#include <cmath>

#include "sim/world.hpp"

namespace needlebench::experiment {

AuditedTracker::AuditedTracker(vision::NeedleTracker& inner, const geometry::Vec3& viewing_axis)
    : inner_(inner), axis_(viewing_axis.normalized()) {}

geometry::Pose AuditedTracker::observe(const sim::World& world) {
  return track(world, vision::TrackingHint{}).needle;
}

vision::NeedleObservation AuditedTracker::track(const sim::World& world,
                                                const vision::TrackingHint& hint) {
  const vision::NeedleObservation o = inner_.track(world, hint);
  record(world, o);
  return o;
}

void AuditedTracker::record(const sim::World& world, const vision::NeedleObservation& o) {
  ++sums_.observations;
  if (o.lost) {
    ++sums_.lost;
    return;
  }
  const geometry::Pose truth = world.needlePose();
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

}  // namespace needlebench::experiment
