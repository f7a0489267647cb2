// The planner's random draws. They come from an explicit util::Rng, never from OMPL's
// process-global RNG (OMPL issue 1200), and use the raw 64-bit outputs rather than <random>
// distributions, whose algorithms differ between standard libraries.
#pragma once

#include "geometry/pose.hpp"
#include "util/seed.hpp"

namespace needlebench::planning {

double uniform01(util::Rng& rng);         // in [0, 1)
int uniformIndex(util::Rng& rng, int n);  // in [0, n), n > 0, unbiased

// Uniform over SO(3) (Shoemake, "Uniform random rotations", Graphics Gems III, 1992).
geometry::Quat uniformRotation(util::Rng& rng);

// Position uniform in the cube centre ± half_extent, orientation uniform.
geometry::Pose uniformPose(const geometry::Vec3& centre, double half_extent, util::Rng& rng);

}  // namespace needlebench::planning
