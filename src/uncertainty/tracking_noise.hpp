// Noise of the vision-based needle tracker (paper Section VI-A, Tables II and III).
//
// The tracker reports the true needle pose plus noise redrawn at every observation. The
// noise changes only what the executor is told, never the simulated needle.
//   Orientation: R_obs = Rot(a, w) * R_true, a rotation in the world frame about the needle
//     origin by w ~ N(0, sigma_rotation) about a uniformly random unit axis a (three standard
//     normals, normalised). The position is not moved by it.
//   Position: p_obs = p_true + N(0, sigma_depth) * d + N(0, sigma_lateral) * (x and y each),
//     where d is the camera's depth axis and x, y its image-plane axes, all in world
//     coordinates. MuJoCo cameras look along their local -z, so d = -(z column) of
//     world_T_camera's rotation and x, y are its x and y columns (the sign of d only fixes
//     what a positive depth error means: farther from the camera).
//
// Draws: if every sigma is 0 the input is returned exactly and no draws are consumed.
// Otherwise seven standard normals are drawn from one std::normal_distribution, in the order
// axis (3), angle, depth, lateral x, lateral y, whatever the individual sigmas (the axis triple
// is redrawn in the measure-zero case that it is exactly 0). A component whose sigma is 0
// contributes exactly nothing. So from the same generator state the noise scales linearly with
// each sigma (common random numbers across conditions), and the same state always gives the
// same observation. Exact values are reproducible per standard library (libstdc++ here), since
// std::normal_distribution is implementation-defined.
#pragma once

#include "geometry/pose.hpp"
#include "util/seed.hpp"

namespace needlebench::uncertainty {

struct TrackingNoiseSpec {
  double sigma_rotation = 0.0;  // rad
  double sigma_depth = 0.0;     // m, along the camera depth axis
  double sigma_lateral = 0.0;   // m, along each of the two image-plane axes

  // Throws std::invalid_argument naming the offending field: every sigma finite and >= 0.
  void validate() const;
  bool noiseless() const;
};

// An observation of the needle pose. Validates the spec.
geometry::Pose addTrackingNoise(const geometry::Pose& true_world_T_needle,
                                const geometry::Pose& world_T_camera, const TrackingNoiseSpec& spec,
                                util::Rng& rng);

}  // namespace needlebench::uncertainty
