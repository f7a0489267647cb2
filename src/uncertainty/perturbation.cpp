#include "uncertainty/perturbation.hpp"

#include <cmath>
#include <random>
#include <stdexcept>
#include <string>

#include "util/checks.hpp"

namespace needlebench::uncertainty {

void PerturbationSpec::validate() const {
  util::requireNonNegative(magnitude, "PerturbationSpec.magnitude");
  util::requireNonNegative(jitter, "PerturbationSpec.jitter");
  util::requireNonNegative(p_normal, "PerturbationSpec.p_normal");
  util::requireNonNegative(p_radial, "PerturbationSpec.p_radial");
  util::requireNonNegative(p_tangent, "PerturbationSpec.p_tangent");
  const double sum = p_normal + p_radial + p_tangent;
  if (std::abs(sum - 1.0) > 1e-9) {
    throw std::invalid_argument(
        "PerturbationSpec.p_normal + p_radial + p_tangent must sum to 1, got " +
        std::to_string(sum));
  }
}

const char* toString(PerturbationHold hold) {
  return hold == PerturbationHold::kAttach ? "attach" : "contact";
}

AxisMask heldAxes(const geometry::Pose& world_T_graspframe, const geometry::Vec3& out_of_plane) {
  const double limit = std::sin(kMaxHeldTilt);
  const geometry::Mat3& r = world_T_graspframe.linear();
  // Mask order Z_p, R_p, T_p; frame columns x = T_p, y = inward radial, z = Z_p.
  const std::array<int, 3> column{2, 1, 0};
  AxisMask held{};
  for (std::size_t i = 0; i < 3; ++i) {
    held[i] = std::abs(r.col(column[i]).normalized().dot(out_of_plane)) <= limit;
  }
  return held;
}

const char* toString(PerturbationAxis axis) {
  switch (axis) {
    case PerturbationAxis::kNormal:
      return "normal";
    case PerturbationAxis::kRadial:
      return "radial";
    case PerturbationAxis::kTangent:
      return "tangent";
  }
  return "unknown";
}

Perturbation drawPerturbation(const PerturbationSpec& spec,
                              const geometry::Pose& world_T_graspframe, util::Rng& rng,
                              const AxisMask& allowed) {
  spec.validate();
  Perturbation result;
  result.point = world_T_graspframe.translation();
  result.world_axis = world_T_graspframe.linear().col(2).normalized();
  if (!spec.enabled) return result;
  const double w_normal = allowed[0] ? spec.p_normal : 0.0;
  const double w_radial = allowed[1] ? spec.p_radial : 0.0;
  const double w_tangent = allowed[2] ? spec.p_tangent : 0.0;
  if (!(w_normal + w_radial + w_tangent > 0.0)) {
    result.none_held = true;
    return result;
  }

  // Fixed draw order (axis, sign, jitter) is part of the reproducibility contract. The
  // distribution normalises the masked weights itself (the renormalisation).
  std::discrete_distribution<int> pick_axis({w_normal, w_radial, w_tangent});
  std::bernoulli_distribution positive(0.5);
  std::uniform_real_distribution<double> jitter(-spec.jitter, spec.jitter);
  const int axis = pick_axis(rng);
  const double sign = positive(rng) ? 1.0 : -1.0;
  result.angle = sign * (spec.magnitude + jitter(rng));

  // Frame columns: x = T_p, y = inward radial, z = Z_p.
  switch (axis) {
    case 0:
      result.axis = PerturbationAxis::kNormal;
      result.world_axis = world_T_graspframe.linear().col(2);
      break;
    case 1:
      result.axis = PerturbationAxis::kRadial;
      result.world_axis = world_T_graspframe.linear().col(1);
      break;
    default:
      result.axis = PerturbationAxis::kTangent;
      result.world_axis = world_T_graspframe.linear().col(0);
      break;
  }
  // Guards against a caller's frame that is only nearly orthonormal.
  result.world_axis.normalize();
  return result;
}

geometry::Pose applyPerturbation(const geometry::Pose& world_T_needle,
                                 const Perturbation& perturbation) {
  // (t - P) + P need not round back to t; a zero perturbation must leave the pose untouched.
  if (perturbation.angle == 0.0) return world_T_needle;
  return geometry::rotateAboutWorldAxis(world_T_needle, perturbation.point, perturbation.world_axis,
                                        perturbation.angle);
}

}  // namespace needlebench::uncertainty
