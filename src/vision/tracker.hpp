// The needle tracker the executors observe the needle through (the paper's UpdateNeedlePose):
// the one interface execution/ talks to. Trackers: NoisyTracker (the truth plus Gaussian noise,
// the paper's), StereoTracker (renders the endoscope pair and fits the needle), FusedTracker
// (the held needle's grasp offset carried by the joint readings, corrected by stereo looks).
// Every tracker is handed a vision::SensorView (rendered images, believed cameras, joint readings,
// time, the nominal scene) and what the caller tells it (hints, handoff notices), never the
// World. The Gaussian one is the runner's simulated sensor: it gets the truth at construction.
#pragma once

#include <optional>
#include <string>

#include "geometry/pose.hpp"
#include "sim/world.hpp"
#include "uncertainty/tracking_noise.hpp"
#include "util/seed.hpp"
#include "vision/sensor_view.hpp"

namespace needlebench::vision {

// One observation of the needle as a tracker reports it.
struct NeedleObservation {
  geometry::Pose needle = geometry::Pose::Identity();  // reported world_T_needle
  double confidence = 1.0;                             // in [0, 1]
  // No usable estimate (needle out of view, mostly hidden, poor fit): `needle` is the tracker's
  // best guess and must not be acted on; `why` says what went wrong.
  bool lost = false;
  std::string why;
  // The tracker's own 1-sigma uncertainty of the report (largest axis; 0: it does not say): of
  // the needle frame's origin (m) and of its orientation (rad).
  double sigma_position = 0.0;
  double sigma_rotation = 0.0;
};

// What the caller knows that can help a tracker find the needle.
struct TrackingHint {
  // A guess of world_T_needle, e.g. the holding tool tip composed with the planned grasp.
  std::optional<geometry::Pose> prior;
  // The arm holding the needle (-1: unknown) and its tool tip as the executor believes it (joint
  // readings through the nominal kinematics): a tracker may carry its last estimate along with
  // that believed tip since then.
  int holding_arm = -1;
  std::optional<geometry::Pose> holding_tip;
};

// A handoff as the robot knows it, told when the giving jaws open: which arm gave the needle and
// which received it, and both tool tips as the robot believes them then (joint readings through
// the nominal kinematics).
struct HandoffNotice {
  int giving = -1;
  int receiving = -1;
  geometry::Pose giving_tip = geometry::Pose::Identity();
  geometry::Pose receiving_tip = geometry::Pose::Identity();
};

class NeedleTracker {
 public:
  virtual ~NeedleTracker() = default;
  // The reported world_T_needle. Never changes the simulated needle.
  virtual geometry::Pose observe(const SensorView& view) = 0;
  // The reported pose with its confidence and whether the track is lost. By default observe()
  // with full confidence, never lost (a tracker that always sees the needle).
  virtual NeedleObservation track(const SensorView& view, const TrackingHint& hint = {});
  // Told at every handoff's release (ExecutionContext::runHandoff); by default ignored.
  virtual void handedOff(const HandoffNotice& /*notice*/) {}
};

// Truth from the simulation plus noise redrawn at each observation, expressed along the axes of
// the endoscope camera (depth = its viewing axis): the paper's sensor, not a method. The runner
// gives it `truth` (which must outlive it) at construction; it ignores the view.
class NoisyTracker : public NeedleTracker {
 public:
  NoisyTracker(const uncertainty::TrackingNoiseSpec& noise, const geometry::Pose& world_T_camera,
               util::Rng& rng, const sim::World& truth);
  geometry::Pose observe(const SensorView& view) override;
  // observe(), never lost, with the noise's sigmas as its uncertainty.
  NeedleObservation track(const SensorView& view, const TrackingHint& hint = {}) override;

 private:
  const sim::World& truth_;
  uncertainty::TrackingNoiseSpec noise_;
  geometry::Pose camera_;
  util::Rng& rng_;
};

}  // namespace needlebench::vision
