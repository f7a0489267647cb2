#include "experiment/stats.hpp"

#include <algorithm>
#include <cmath>

namespace needlebench::experiment {

Interval wilson(int successes, int n, double z) {
  if (n <= 0) return {0.0, 1.0};
  const double nn = static_cast<double>(n);
  const double p = static_cast<double>(std::clamp(successes, 0, n)) / nn;
  const double z2 = z * z;
  const double denominator = 1.0 + z2 / nn;
  const double centre = (p + z2 / (2.0 * nn)) / denominator;
  const double half = z * std::sqrt(p * (1.0 - p) / nn + z2 / (4.0 * nn * nn)) / denominator;
  // Exact at the ends: 0 successes give low 0, n successes give high 1.
  const double low = successes <= 0 ? 0.0 : std::max(0.0, centre - half);
  const double high = successes >= n ? 1.0 : std::min(1.0, centre + half);
  return {low, high};
}

namespace {
// Tolerance for counts that sit exactly on the band's edge.
constexpr double kEdge = 1e-9;
}  // namespace

CountBand binomialBand(int n, double p_reference, double z) {
  if (n <= 0) return {0, 0};
  const double p = std::clamp(p_reference, 0.0, 1.0);
  const double nn = static_cast<double>(n);
  const double centre = nn * p;
  const double half = z * std::sqrt(nn * p * (1.0 - p));
  const int low = std::max(0, static_cast<int>(std::ceil(centre - half - kEdge)));
  const int high = std::min(n, static_cast<int>(std::floor(centre + half + kEdge)));
  return {low, high};
}

bool withinBinomialBand(int observed, int n, double p_reference, double z) {
  if (n <= 0) return true;
  if (observed < 0 || observed > n) return false;
  const CountBand band = binomialBand(n, p_reference, z);
  return observed >= band.low && observed <= band.high;
}

}  // namespace needlebench::experiment
