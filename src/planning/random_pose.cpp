#include "planning/random_pose.hpp"

#include <cmath>
#include <cstdint>
#include <limits>

namespace needlebench::planning {

double uniform01(util::Rng& rng) {
  // The top 53 bits fill a double's mantissa exactly.
  return static_cast<double>(rng() >> 11) * 0x1.0p-53;
}

int uniformIndex(util::Rng& rng, int n) {
  const auto range = static_cast<std::uint64_t>(n);
  // Reject the incomplete last block of size `range` so every index is equally likely.
  const std::uint64_t limit =
      std::numeric_limits<std::uint64_t>::max() - std::numeric_limits<std::uint64_t>::max() % range;
  std::uint64_t x = rng();
  while (x >= limit) {
    x = rng();
  }
  return static_cast<int>(x % range);
}

geometry::Quat uniformRotation(util::Rng& rng) {
  constexpr double kTwoPi = 6.28318530717958647692;
  const double u1 = uniform01(rng);
  const double u2 = uniform01(rng);
  const double u3 = uniform01(rng);
  const double a = std::sqrt(1.0 - u1);
  const double b = std::sqrt(u1);
  // Eigen's constructor order is (w, x, y, z).
  return geometry::Quat(b * std::cos(kTwoPi * u3), a * std::sin(kTwoPi * u2),
                        a * std::cos(kTwoPi * u2), b * std::sin(kTwoPi * u3));
}

geometry::Pose uniformPose(const geometry::Vec3& centre, double half_extent, util::Rng& rng) {
  geometry::Vec3 p;
  for (int i = 0; i < 3; ++i) {
    p(i) = centre(i) + half_extent * (2.0 * uniform01(rng) - 1.0);
  }
  const geometry::Quat q = uniformRotation(rng);
  return geometry::makePose(p, q);
}

}  // namespace needlebench::planning
