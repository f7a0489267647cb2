// Binomial statistics for success rates: Wilson score intervals for the tables and a band check
// for CI regression of success counts.
#pragma once

namespace needlebench::experiment {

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

}  // namespace needlebench::experiment
