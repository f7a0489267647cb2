#include "execution/reobserve.hpp"

#include <algorithm>
#include <cstdio>
#include <stdexcept>

namespace needlebench::execution {

void ReobservePolicy::validate() const {
  const auto fail = [](const char* what) {
    throw std::invalid_argument(std::string("ReobservePolicy.") + what);
  };
  if (!(below >= 0.0 && below <= 1.0)) fail("below must be in [0, 1]");
  if (max < 0) fail("max must be >= 0");
  if (!(angle >= 0.0 && angle <= 1.0)) fail("angle must be in [0, 1] rad");
  if (!(shift >= 0.0 && shift <= 0.02)) fail("shift must be in [0, 0.02] m");
  if (!(min_gain >= 0.0 && min_gain <= 1.0)) fail("min_gain must be in [0, 1]");
}

ReobserveChoice rankReobserveMotions(const motion::ArmSetup& setup, int arm,
                                     const vision::ArmReadings& readings,
                                     const geometry::Pose& needle, const ReobservePolicy& policy,
                                     vision::VisibilityPredictor& predictor) {
  const auto a = static_cast<std::size_t>(arm);
  const robot::JointVector& q = readings.q[a];
  const geometry::Pose tip = setup.base[a] * setup.kinematics.forward(q);
  const geometry::Pose tip_T_needle = tip.inverse() * needle;
  ReobserveChoice choice;
  choice.current_share = predictor.predict(needle, readings).share;

  // The candidates as new tip poses.
  std::vector<std::pair<std::string, geometry::Pose>> tips;
  char what[96];
  if (policy.angle > 0.0) {
    static const char* const kAxis[3] = {"x", "y", "z"};
    for (int axis = 0; axis < 3; ++axis) {
      for (const double angle :
           {policy.angle, -policy.angle, 0.5 * policy.angle, -0.5 * policy.angle}) {
        geometry::Pose turned = tip;
        turned.linear() =
            tip.linear() * geometry::rotationAboutAxis(geometry::Vec3::Unit(axis), angle);
        std::snprintf(what, sizeof what, "turn %+.2f rad about the tip's %s axis", angle,
                      kAxis[axis]);
        tips.emplace_back(what, turned);
      }
    }
  }
  if (policy.shift > 0.0) {
    const geometry::Mat3& camera = predictor.cameras()[0].world_T_camera.linear();
    static const char* const kImageAxis[2] = {"across", "up"};
    for (int axis = 0; axis < 2; ++axis) {
      for (const double s : {policy.shift, -policy.shift}) {
        geometry::Pose moved = tip;
        moved.translation() += s * camera.col(axis);
        std::snprintf(what, sizeof what, "shift %+.1f mm %s the view", 1e3 * s, kImageAxis[axis]);
        tips.emplace_back(what, moved);
      }
    }
  }

  for (const auto& [motion, world_tip] : tips) {
    const robot::IkResult ik = motion::solveTip(setup, arm, world_tip, q);
    if (!ik.ok()) continue;
    vision::ArmReadings moved = readings;
    moved.q[a] = ik.q;
    ReobserveCandidate c;
    c.motion = motion;
    c.q = ik.q;
    c.needle = setup.base[a] * setup.kinematics.forward(ik.q) * tip_T_needle;
    c.share = predictor.predict(c.needle, moved).share;
    choice.candidates.push_back(std::move(c));
  }
  // Best first; ties keep the order above (the larger turn first).
  std::stable_sort(
      choice.candidates.begin(), choice.candidates.end(),
      [](const ReobserveCandidate& x, const ReobserveCandidate& y) { return x.share > y.share; });
  return choice;
}

}  // namespace needlebench::execution
