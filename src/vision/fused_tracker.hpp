// A needle tracker that fuses the kinematics with vision (the lumped-error filters of the
// tool- and needle-tracking literature, ../shared/DESIGN.md): for a held needle its state is
// the needle's pose in the believed holding jaw, a 6-DoF grasp offset tip_T_needle, with a
// covariance. Between looks the joint readings carry it (the believed tip, from the readings
// through the nominal kinematics, times the offset); each stereo look (vision::StereoTracker,
// seeded at the prediction) is a measurement of the offset, its chamfer-and-coverage fit's
// predicted sigmas (floored, and widened as its confidence drops) the measurement noise, and a
// chi-square gate on the innovation rejects outliers (a fit turned end for end, mirrored or
// on the wrong wire).
//
// An extended Kalman filter on the offset, not a particle filter: given the grasp, the offset's
// posterior is unimodal and narrow (millimetres, hundredths of a radian), the stereo fit already
// searches the local modes of the image likelihood with its own particles and Levenberg-Marquardt,
// and one look then costs one fit instead of hundreds of likelihood evaluations (the issue's
// 20 ms a look). The filter is linear in the error state (the measurement is the offset itself),
// so the update is exact for it and deterministic.
//
// Error state: [dt; dphi], in the holding tip's frame, a rotation dphi about the tip's origin (the
// grasp point, about which a jaw's needle pivots) and a translation dt after it:
// true = (Exp(dphi), dt) * estimate.
//
// A mostly hidden needle: when a look gives no usable fit (not seen, confidence below
// min_confidence, or gated out), the prediction is reported, its covariance grown by the process
// noise of a look; the track is lost only when the reported uncertainty exceeds
// max_sigma_position / max_sigma_rotation. Confident fits the gate rejects `reacquire_after`
// times in a row restart the filter from the fit (the grasp changed beyond the gate: a slip).
// At a handoff (handedOff) the receiving jaw's offset starts from the last estimate, with the
// covariance carried over and the handoff's noise added. A needle no jaw holds is tracked by the
// stereo tracker as it is.
//
// Nothing here reads the simulation's truth: it sees the SensorView (through the stereo
// tracker), the hint's believed tips and the handoff notices. Draws: only the stereo tracker's.
#pragma once

#include <memory>
#include <optional>
#include <string>

#include <Eigen/Core>

#include "vision/stereo_tracker.hpp"
#include "vision/tracker.hpp"

namespace needlebench::vision {

using Matrix6 = Eigen::Matrix<double, 6, 6>;
using Vector6 = Eigen::Matrix<double, 6, 1>;

struct FusedTrackerSettings {
  StereoTrackerSettings stereo;  // how it looks
  // The first estimate of the offset, from the plan's grasp (the hint's prior).
  double prior_sigma_position = 0.002;  // m
  double prior_sigma_rotation = 0.1;    // rad
  // Process noise added at every look: the offset drifts (creep, small slips).
  double process_sigma_position = 0.0003;  // m
  double process_sigma_rotation = 0.02;    // rad
  // Added at a handoff: the snap and the perturbation at the release.
  double handoff_sigma_position = 0.001;  // m
  double handoff_sigma_rotation = 0.2;    // rad
  // Floors of the measurement noise, along the left camera's image axes (lateral), its viewing
  // axis (depth), and of the orientation; the fit's predicted sigmas when larger. Divided by the
  // fit's confidence (a partly hidden needle's fit is worse).
  double measurement_sigma_lateral = 0.0003;  // m
  double measurement_sigma_depth = 0.001;     // m
  double measurement_sigma_rotation = 0.03;   // rad
  // Fits with less confidence are not used (the prediction is reported).
  double min_confidence = 0.3;
  // Squared Mahalanobis distance of the innovation beyond which a fit is rejected (chi-square,
  // 6 DoF: 22.46 is the 99.9 % quantile).
  double gate = 22.46;
  // Confident fits (not lost) rejected this many looks in a row restart the filter from the fit.
  int reacquire_after = 2;
  // The reported uncertainty (1 sigma, largest axis) beyond which the track is lost. A turn of
  // 0.3 rad about the grasp point alone moves the needle's origin 3.75 mm.
  double max_sigma_position = 0.008;  // m, of the needle frame's origin
  double max_sigma_rotation = 0.3;    // rad

  // Throws std::invalid_argument naming the field.
  void validate() const;
};

// What the filter did at the last look (tests, benchmarks).
struct FusedLookDetail {
  bool held = false;          // the needle was held: the filter ran (else: the stereo tracker's)
  bool fit_used = false;      // the look's fit updated the offset
  bool rejected = false;      // a fit was there but the gate rejected it
  bool reacquired = false;    // the filter restarted from the fit
  double mahalanobis2 = 0.0;  // of the innovation, when there was a fit
  NeedleObservation stereo;   // the stereo look's own report
};

class FusedTracker : public NeedleTracker {
 public:
  FusedTracker(const FusedTrackerSettings& settings, const geometry::NeedleShape& shape,
               util::Rng& rng);

  geometry::Pose observe(const SensorView& view) override;
  NeedleObservation track(const SensorView& view, const TrackingHint& hint = {}) override;
  void handedOff(const HandoffNotice& notice) override;

  // The filter's state: the holding arm (-1: none yet), tip_T_needle and its covariance.
  int arm() const { return arm_; }
  const geometry::Pose& offset() const { return offset_; }
  const Matrix6& covariance() const { return covariance_; }
  const FusedLookDetail& lastLook() const { return look_; }
  const StereoTracker& stereo() const { return stereo_; }

  // 1-sigma (largest axis) of the needle frame's origin and of the orientation for an offset
  // covariance (in the tip frame) and offset.
  static double sigmaPosition(const Matrix6& covariance, const geometry::Pose& tip_T_needle);
  static double sigmaRotation(const Matrix6& covariance);

 private:
  // Starts the filter on `arm` at offset `tip_T_needle` with covariance `p`.
  void start(int arm, const geometry::Pose& tip_T_needle, const Matrix6& p);
  // Measurement noise of a fit in the tip frame.
  Matrix6 measurementNoise(const NeedleObservation& fit, const geometry::Pose& world_T_tip) const;
  // The report from the filter's state at `world_T_tip`.
  NeedleObservation report(const geometry::Pose& world_T_tip, const std::string& why_unseen);

  FusedTrackerSettings settings_;
  StereoTracker stereo_;
  int arm_ = -1;
  geometry::Pose offset_ = geometry::Pose::Identity();  // tip_T_needle
  Matrix6 covariance_ = Matrix6::Zero();
  int rejected_in_a_row_ = 0;
  int unseen_in_a_row_ = 0;
  std::optional<geometry::Pose> last_world_;  // the last report that was not lost
  FusedLookDetail look_;
};

}  // namespace needlebench::vision
