// Needle pose perturbation at a handoff (paper Section VI-A).
//
// After the releasing gripper opens, the needle snaps about an axis through the new grasp
// point P: the needle normal Z_p with probability 0.5, the radial axis R_p 0.25, the tangent
// T_p 0.25, by angle sign * (theta + U(-jitter, jitter)) with sign +1 or -1 equally likely.
// Whether a handoff is perturbed at all (never the last one, paper footnote 2) is the
// executor's decision, not this module's.
//
// Draws: an enabled spec consumes, in this order, one std::discrete_distribution (axis), one
// std::bernoulli_distribution (sign) and one std::uniform_real_distribution (jitter) from the
// generator; a disabled spec consumes none. Same generator state => same perturbation. The
// distributions are implementation-defined, so exact values are reproducible per standard
// library (libstdc++ here), not across libraries.
#pragma once

#include "geometry/pose.hpp"
#include "util/seed.hpp"

namespace needlebench::uncertainty {

struct PerturbationSpec {
  bool enabled = false;
  double magnitude = 0.0;   // rad, theta
  double jitter = 0.01;     // rad, half-width of the uniform added to theta
  double p_normal = 0.5;    // about Z_p
  double p_radial = 0.25;   // about R_p
  double p_tangent = 0.25;  // about T_p

  // Throws std::invalid_argument naming the offending field: magnitude and jitter finite and
  // >= 0, probabilities finite and >= 0 and summing to 1 within 1e-9. A jitter larger than
  // the magnitude is allowed; then theta + U can cross zero and flip the drawn sign.
  void validate() const;
};

enum class PerturbationAxis { kNormal, kRadial, kTangent };

// "normal", "radial", "tangent".
const char* toString(PerturbationAxis axis);

// One drawn perturbation, in world coordinates: rotate the needle by `angle` (signed, rad,
// right-handed about world_axis) about the line through `point` with direction `world_axis`.
struct Perturbation {
  PerturbationAxis axis = PerturbationAxis::kNormal;
  double angle = 0.0;
  geometry::Vec3 point = geometry::Vec3::Zero();
  geometry::Vec3 world_axis = geometry::Vec3::UnitZ();  // unit
};

// Draws a perturbation about the grasp point. world_T_graspframe is the needle's arc frame
// at P (geometry::arcFrame composed with the needle pose): its x column is T_p, y the inward
// radial (-R_p; the sign is immaterial as the angle's sign is symmetric), z is Z_p. Validates
// the spec. A disabled spec yields angle 0 about Z_p and consumes no draws.
Perturbation drawPerturbation(const PerturbationSpec& spec,
                              const geometry::Pose& world_T_graspframe, util::Rng& rng);

// The needle pose after the rigid rotation `perturbation` (P stays where it is). Angle 0
// returns world_T_needle exactly.
geometry::Pose applyPerturbation(const geometry::Pose& world_T_needle,
                                 const Perturbation& perturbation);

}  // namespace needlebench::uncertainty
