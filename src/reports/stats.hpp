// Binomial statistics for success rates: Wilson score intervals for the tables, a band check
// for CI regression of success counts against a known rate, and Fisher's exact test of two
// samples (the smoke regression against its committed reference, tests/regression); and the
// quantile of the reports' and the benches' medians and tails.
#pragma once

#include <vector>

namespace needlebench::reports {

// The q-quantile (q in [0, 1]) of `v`: its element of rank round(q (n - 1)) in ascending order,
// no interpolation, so that it is always a measured value; 0 when `v` is empty.
double quantile(std::vector<double> v, double q);

struct Interval {
  double low = 0;
  double high = 1;
};

// Wilson score interval of a binomial proportion (95% for z = 1.96). With n = 0 it is [0, 1].
Interval wilson(int successes, int n, double z = 1.96);

// Two-sided score-test band of Binomial(n, p): the counts k with |k - n p| <= z sqrt(n p (1 - p)),
// as [lowest, highest] count. Exactly the k whose Wilson interval contains p.
struct CountBand {
  int low = 0;
  int high = 0;
};
CountBand binomialBand(int n, double p_reference, double z = 1.96);

// True when `observed` successes out of n are consistent with the reference success
// probability at level z (equivalently: p_reference lies in wilson(observed, n, z)).
bool withinBinomialBand(int observed, int n, double p_reference, double z = 1.96);

// Two-sided p-value of Fisher's exact test that k1 successes of n1 and k2 of n2 come from one
// success probability: with the margins fixed (k1 + k2 successes in n1 + n2 trials), the sum of
// the hypergeometric probabilities of the tables no more likely than the observed one.
double fisherExactP(int k1, int n1, int k2, int n2);

// The counts k of a sample of n that Fisher's exact test at level alpha does not tell apart
// from a reference of k_reference successes in n_reference: [low, high]. Derived from both
// sample sizes; the wider the smaller either is.
CountBand twoSampleBand(int k_reference, int n_reference, int n, double alpha);
// True when k of n is inside twoSampleBand(k_reference, n_reference, n, alpha) (p >= alpha).
bool consistentWithReference(int k, int n, int k_reference, int n_reference, double alpha);

}  // namespace needlebench::reports
