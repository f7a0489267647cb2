#include "vision/fused_tracker.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>

#include <Eigen/Dense>

#include "util/checks.hpp"

namespace needlebench::vision {
namespace {

using geometry::Mat3;
using geometry::Pose;
using geometry::Vec3;

Mat3 skew(const Vec3& v) {
  Mat3 s;
  s << 0.0, -v.z(), v.y(), v.z(), 0.0, -v.x(), -v.y(), v.x(), 0.0;
  return s;
}

Vec3 logRotation(const Mat3& r) {
  const Eigen::AngleAxisd aa(r);
  return aa.angle() * aa.axis();
}

Mat3 expRotation(const Vec3& phi) {
  const double angle = phi.norm();
  if (angle < 1e-15) return Mat3::Identity();
  return Eigen::AngleAxisd(angle, phi / angle).toRotationMatrix();
}

// (Exp(dphi), dt): the correction that error state [dt; dphi] stands for.
Pose correction(const Vector6& delta) {
  Pose c = Pose::Identity();
  c.linear() = expRotation(delta.tail<3>());
  c.translation() = delta.head<3>();
  return c;
}

// The error state that takes `estimate` to `measured` (both tip_T_needle).
Vector6 innovation(const Pose& estimate, const Pose& measured) {
  const Vec3 phi = logRotation(measured.linear() * estimate.linear().transpose());
  Vector6 nu;
  nu.head<3>() = measured.translation() - expRotation(phi) * estimate.translation();
  nu.tail<3>() = phi;
  return nu;
}

Matrix6 diagonal(double position, double rotation) {
  Vector6 d;
  d << position * position, position * position, position * position, rotation * rotation,
      rotation * rotation, rotation * rotation;
  return d.asDiagonal();
}

double largestEigenvalue(const Mat3& m) {
  const Eigen::SelfAdjointEigenSolver<Mat3> solver(0.5 * (m + m.transpose()),
                                                   Eigen::EigenvaluesOnly);
  return std::max(0.0, solver.eigenvalues().maxCoeff());
}

}  // namespace

void FusedTrackerSettings::validate() const {
  stereo.validate();
  const auto positive = [](double v, const char* name) {
    if (!(v > 0.0))
      throw std::invalid_argument(std::string("FusedTrackerSettings.") + name +
                                  " must be > 0, got " + std::to_string(v));
  };
  positive(prior_sigma_position, "prior_sigma_position");
  positive(prior_sigma_rotation, "prior_sigma_rotation");
  util::requireNonNegative(process_sigma_position, "FusedTrackerSettings.process_sigma_position");
  util::requireNonNegative(process_sigma_rotation, "FusedTrackerSettings.process_sigma_rotation");
  util::requireNonNegative(handoff_sigma_position, "FusedTrackerSettings.handoff_sigma_position");
  util::requireNonNegative(handoff_sigma_rotation, "FusedTrackerSettings.handoff_sigma_rotation");
  positive(measurement_sigma_lateral, "measurement_sigma_lateral");
  positive(measurement_sigma_depth, "measurement_sigma_depth");
  positive(measurement_sigma_rotation, "measurement_sigma_rotation");
  if (!(min_confidence > 0.0 && min_confidence <= 1.0)) {
    throw std::invalid_argument("FusedTrackerSettings.min_confidence must be in (0, 1]");
  }
  positive(gate, "gate");
  if (reacquire_after < 1) {
    throw std::invalid_argument("FusedTrackerSettings.reacquire_after must be >= 1");
  }
  positive(max_sigma_position, "max_sigma_position");
  positive(max_sigma_rotation, "max_sigma_rotation");
}

FusedTracker::FusedTracker(const FusedTrackerSettings& settings, const geometry::NeedleShape& shape,
                           util::Rng& rng)
    : settings_(settings), stereo_(settings.stereo, shape, rng) {
  settings_.validate();
}

double FusedTracker::sigmaPosition(const Matrix6& p, const Pose& tip_T_needle) {
  // The needle origin moves by dt + dphi x t (t: the origin in the tip frame).
  Eigen::Matrix<double, 3, 6> j;
  j.leftCols<3>() = Mat3::Identity();
  j.rightCols<3>() = -skew(tip_T_needle.translation());
  return std::sqrt(largestEigenvalue(j * p * j.transpose()));
}

double FusedTracker::sigmaRotation(const Matrix6& p) {
  return std::sqrt(largestEigenvalue(p.bottomRightCorner<3, 3>()));
}

void FusedTracker::start(int arm, const Pose& tip_T_needle, const Matrix6& p) {
  arm_ = arm;
  offset_ = tip_T_needle;
  covariance_ = p;
  rejected_in_a_row_ = 0;
}

Pose FusedTracker::observe(const SensorView& view) { return track(view).needle; }

void FusedTracker::handedOff(const HandoffNotice& notice) {
  if (arm_ != notice.giving) {
    // No estimate on the giving jaw: the receiving one starts from the last report, if any.
    if (last_world_) {
      start(notice.receiving, notice.receiving_tip.inverse() * *last_world_,
            diagonal(settings_.prior_sigma_position, settings_.prior_sigma_rotation));
    }
    return;
  }
  const Pose world_T_needle = notice.giving_tip * offset_;
  // The covariance in the receiving tip's terms: world axes, the rotation about the receiving
  // tip's origin (moving the translation by dphi x (r - g)), then the receiving tip's axes.
  const Mat3& rg = notice.giving_tip.linear();
  const Mat3& rr = notice.receiving_tip.linear();
  const Vec3 lever = notice.receiving_tip.translation() - notice.giving_tip.translation();
  Matrix6 m = Matrix6::Zero();
  m.topLeftCorner<3, 3>() = rr.transpose() * rg;
  m.topRightCorner<3, 3>() = -rr.transpose() * skew(lever) * rg;
  m.bottomRightCorner<3, 3>() = rr.transpose() * rg;
  const Matrix6 p = m * covariance_ * m.transpose() +
                    diagonal(settings_.handoff_sigma_position, settings_.handoff_sigma_rotation);
  start(notice.receiving, notice.receiving_tip.inverse() * world_T_needle, p);
  last_world_ = world_T_needle;
}

Matrix6 FusedTracker::measurementNoise(const NeedleObservation& fit,
                                       const Pose& world_T_tip) const {
  const StereoObservationDetail& d = stereo_.lastDetail();
  const double scale = 1.0 / std::max(fit.confidence, settings_.min_confidence);
  const double lateral = scale * std::max(settings_.measurement_sigma_lateral, d.fit.sigma_lateral);
  const double depth = scale * std::max(settings_.measurement_sigma_depth, d.fit.sigma_depth);
  const double rotation =
      scale * std::max(settings_.measurement_sigma_rotation, d.fit.sigma_rotation);
  const Mat3 tip_R_camera =
      world_T_tip.linear().transpose() * d.believed_cameras[0].world_T_camera.linear();
  const Vec3 camera_variances(lateral * lateral, lateral * lateral, depth * depth);
  Matrix6 r = Matrix6::Zero();
  r.topLeftCorner<3, 3>() = tip_R_camera * camera_variances.asDiagonal() * tip_R_camera.transpose();
  r.bottomRightCorner<3, 3>() = rotation * rotation * Mat3::Identity();
  return r;
}

NeedleObservation FusedTracker::report(const Pose& world_T_tip, const std::string& why_unseen) {
  NeedleObservation o;
  o.needle = world_T_tip * offset_;
  o.sigma_position = sigmaPosition(covariance_, offset_);
  o.sigma_rotation = sigmaRotation(covariance_);
  const double ratio = std::max(o.sigma_position / settings_.max_sigma_position,
                                o.sigma_rotation / settings_.max_sigma_rotation);
  o.confidence = std::clamp(1.0 - ratio, 0.0, 1.0);
  o.lost = ratio > 1.0;
  if (o.lost) {
    char why[200];
    std::snprintf(why, sizeof(why),
                  "uncertainty beyond bounds: %.2f mm / %.3f rad after %d look%s without a usable "
                  "view",
                  1e3 * o.sigma_position, o.sigma_rotation, unseen_in_a_row_,
                  unseen_in_a_row_ == 1 ? "" : "s");
    o.why = why;
    if (!why_unseen.empty()) o.why += " (last: " + why_unseen + ")";
  } else {
    last_world_ = o.needle;
  }
  return o;
}

NeedleObservation FusedTracker::track(const SensorView& view, const TrackingHint& hint) {
  look_ = FusedLookDetail{};
  if (hint.holding_arm < 0 || !hint.holding_tip) {
    // A free needle: the stereo tracker as it is.
    NeedleObservation o = stereo_.track(view, hint);
    look_.stereo = o;
    if (!o.lost) last_world_ = o.needle;
    return o;
  }
  look_.held = true;
  const Pose& tip = *hint.holding_tip;
  if (arm_ != hint.holding_arm) {
    // A new hold the filter was not told about, or none yet: the plan's grasp, else the last
    // report carried by this jaw from here.
    const std::optional<Pose> start_from = hint.prior ? hint.prior : last_world_;
    if (start_from) {
      start(hint.holding_arm, tip.inverse() * *start_from,
            diagonal(settings_.prior_sigma_position, settings_.prior_sigma_rotation));
    } else {
      // Nothing known: the images alone; a confident fit starts the filter.
      NeedleObservation o = stereo_.track(view, hint);
      look_.stereo = o;
      if (o.lost) return o;
      start(hint.holding_arm, tip.inverse() * o.needle, measurementNoise(o, tip));
      look_.fit_used = true;
      unseen_in_a_row_ = 0;
      return report(tip, "");
    }
  }

  // Predict: the offset carried by the jaw, its uncertainty grown by a look's process noise.
  covariance_ += diagonal(settings_.process_sigma_position, settings_.process_sigma_rotation);
  const Pose predicted = tip * offset_;
  std::vector<Pose> seeds{predicted};
  if (hint.prior) seeds.push_back(*hint.prior);
  const NeedleObservation seen = stereo_.look(view, seeds, predicted);
  look_.stereo = seen;
  const bool has_fit = stereo_.lastDetail().fit.evaluations > 0;
  std::string why_unseen = seen.why;
  if (has_fit && seen.confidence >= settings_.min_confidence) {
    const Pose measured = tip.inverse() * seen.needle;
    const Vector6 nu = innovation(offset_, measured);
    const Matrix6 r = measurementNoise(seen, tip);
    const Matrix6 s = covariance_ + r;
    const Eigen::LDLT<Matrix6> s_ldlt(s);
    look_.mahalanobis2 = nu.dot(s_ldlt.solve(nu));
    if (look_.mahalanobis2 <= settings_.gate) {
      // K = P S^-1; Joseph form keeps the covariance symmetric and positive.
      const Matrix6 k = s_ldlt.solve(covariance_).transpose();
      offset_ = correction(k * nu) * offset_;
      const Matrix6 i_k = Matrix6::Identity() - k;
      covariance_ = i_k * covariance_ * i_k.transpose() + k * r * k.transpose();
      rejected_in_a_row_ = 0;
      look_.fit_used = true;
    } else {
      look_.rejected = true;
      char why[120];
      std::snprintf(why, sizeof(why), "fit rejected by the gate (squared distance %.1f > %.1f)",
                    look_.mahalanobis2, settings_.gate);
      why_unseen = why;
      if (!seen.lost && ++rejected_in_a_row_ >= settings_.reacquire_after) {
        // The same confident disagreement look after look: the grasp moved (a slip).
        start(hint.holding_arm, measured, r);
        look_.reacquired = true;
        look_.fit_used = true;
      }
    }
  }
  unseen_in_a_row_ = look_.fit_used ? 0 : unseen_in_a_row_ + 1;
  return report(tip, why_unseen);
}

}  // namespace needlebench::vision
