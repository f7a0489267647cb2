// Needle pose perturbation at a handoff (paper Section VI-A).
//
// After the releasing gripper opens, the needle snaps about an axis through the new grasp
// point P: the needle normal Z_p with probability 0.5, the radial axis R_p 0.25, the tangent
// T_p 0.25, by angle sign * (theta + U(-jitter, jitter)) with sign +1 or -1 equally likely.
// Whether a handoff is perturbed at all (never the last one, paper footnote 2) is the
// executor's decision, not this module's.
//
// How the receiving jaws keep the perturbed pose (YAML perturbation.hold):
//   contact (the default): the jaws hold it by their pads' contacts. Flat pads hold rotations in
//     their plane only (a pivot about the pad normal, a roll about the wire); a wire turned out of
//     that plane is squeezed back in milliseconds. So the axis is drawn among those the receiving
//     grasp can hold (heldAxes: within kMaxHeldTilt of the pad plane), the paper's weights
//     renormalised over them, and the full angle is applied about it.
//   attach: the paper's own simulator: all three axes at the paper's weights, and the needle is
//     held at the perturbed pose by a kinematic attachment to the receiving jaw (sim::World::
//     attachNeedle) until that jaw next opens.
//
// Draws: an enabled spec consumes, in this order, one std::discrete_distribution (axis), one
// std::bernoulli_distribution (sign) and one std::uniform_real_distribution (jitter) from the
// generator; a disabled spec consumes none. Same generator state => same perturbation. The
// distributions are implementation-defined, so exact values are reproducible per standard
// library (libstdc++ here), not across libraries.
#pragma once

#include <array>

#include "geometry/pose.hpp"
#include "util/seed.hpp"

namespace needlebench::uncertainty {

enum class PerturbationHold { kContact, kAttach };
// "contact", "attach".
const char* toString(PerturbationHold hold);

struct PerturbationSpec {
  bool enabled = false;
  double magnitude = 0.0;   // rad, theta
  double jitter = 0.01;     // rad, half-width of the uniform added to theta
  double p_normal = 0.5;    // about Z_p
  double p_radial = 0.25;   // about R_p
  double p_tangent = 0.25;  // about T_p
  PerturbationHold hold = PerturbationHold::kContact;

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
  // No axis the grasp can hold has a positive weight (custom weights only: T_p, along the wire,
  // is always held): nothing was drawn and the angle is 0.
  bool none_held = false;
};

// Which of the axes Z_p, R_p, T_p (in that order) a grasp may be perturbed about.
using AxisMask = std::array<bool, 3>;
constexpr AxisMask kAllAxes{true, true, true};

// The rule of hold: contact. An axis is held when it lies within kMaxHeldTilt of the pad plane:
// |axis . out_of_plane| <= sin(kMaxHeldTilt), with out_of_plane the unit direction in the pad
// plane across the wire (wire x pad normal). With the grasp set's rolls of 0, 90, 180 and
// 270 deg an arc axis is either in the plane (within the few mrad a grasp is off its nominal
// roll) or perpendicular to it, so the rule only decides at other rolls; 30 deg keeps every axis
// that is mostly held and drops every one that is mostly not (at a 45 deg roll both Z_p and
// R_p are dropped and T_p alone remains). world_T_graspframe as in drawPerturbation.
constexpr double kMaxHeldTilt = 0.5235987755982988;  // rad, 30 deg
AxisMask heldAxes(const geometry::Pose& world_T_graspframe, const geometry::Vec3& out_of_plane);

// Draws a perturbation about the grasp point. world_T_graspframe is the needle's arc frame
// at P (geometry::arcFrame composed with the needle pose): its x column is T_p, y the inward
// radial (-R_p; the sign is immaterial as the angle's sign is symmetric), z is Z_p. The axis is
// drawn among the `allowed` ones, with the spec's weights renormalised over them (the draw
// counts are the same whatever the mask). Validates the spec. A disabled spec yields angle 0
// about Z_p and consumes no draws; so does a mask that leaves no positive weight (none_held).
Perturbation drawPerturbation(const PerturbationSpec& spec,
                              const geometry::Pose& world_T_graspframe, util::Rng& rng,
                              const AxisMask& allowed = kAllAxes);

// The needle pose after the rigid rotation `perturbation` (P stays where it is). Angle 0
// returns world_T_needle exactly.
geometry::Pose applyPerturbation(const geometry::Pose& world_T_needle,
                                 const Perturbation& perturbation);

}  // namespace needlebench::uncertainty
