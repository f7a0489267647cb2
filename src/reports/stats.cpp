#include "reports/stats.hpp"

#include <algorithm>
#include <cmath>

namespace needlebench::reports {

double quantile(std::vector<double> v, double q) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  return v[static_cast<std::size_t>(std::lround(q * static_cast<double>(v.size() - 1)))];
}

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

namespace {
// log C(n, k)
double logChoose(int n, int k) {
  return std::lgamma(n + 1.0) - std::lgamma(k + 1.0) - std::lgamma(n - k + 1.0);
}
// Relative slack for tables as likely as the observed one (rounding in the log-gamma sums).
constexpr double kSameProbability = 1e-7;
}  // namespace

double fisherExactP(int k1, int n1, int k2, int n2) {
  if (n1 <= 0 || n2 <= 0) return 1.0;
  k1 = std::clamp(k1, 0, n1);
  k2 = std::clamp(k2, 0, n2);
  const int m = k1 + k2;  // successes in both
  const int total = n1 + n2;
  // P(x successes in sample 1 | margins), x from max(0, m - n2) to min(n1, m).
  auto probability = [&](int x) {
    return std::exp(logChoose(m, x) + logChoose(total - m, n1 - x) - logChoose(total, n1));
  };
  const double observed = probability(k1);
  double p = 0.0;
  for (int x = std::max(0, m - n2); x <= std::min(n1, m); ++x) {
    const double px = probability(x);
    if (px <= observed * (1.0 + kSameProbability)) p += px;
  }
  return std::min(1.0, p);
}

bool consistentWithReference(int k, int n, int k_reference, int n_reference, double alpha) {
  if (k < 0 || k > n) return false;
  return fisherExactP(k, n, k_reference, n_reference) >= alpha;
}

CountBand twoSampleBand(int k_reference, int n_reference, int n, double alpha) {
  CountBand band{n + 1, -1};
  for (int k = 0; k <= n; ++k) {
    if (!consistentWithReference(k, n, k_reference, n_reference, alpha)) continue;
    band.low = std::min(band.low, k);
    band.high = std::max(band.high, k);
  }
  return band;
}

}  // namespace needlebench::reports
