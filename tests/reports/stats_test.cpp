#include "reports/stats.hpp"

#include <gtest/gtest.h>

#include <vector>

namespace needlebench::reports {
namespace {

// Nearest rank, no interpolation: every quantile is one of the values.
TEST(Quantile, NearestRankOfTheSortedValues) {
  EXPECT_EQ(quantile({}, 0.5), 0.0);
  EXPECT_EQ(quantile({7.0}, 0.95), 7.0);
  const std::vector<double> v{5, 1, 4, 2, 3};  // unsorted on purpose
  EXPECT_EQ(quantile(v, 0.0), 1.0);
  EXPECT_EQ(quantile(v, 0.5), 3.0);
  EXPECT_EQ(quantile(v, 1.0), 5.0);
  EXPECT_EQ(quantile(v, 0.9), 5.0);       // rank round(3.6) = 4
  EXPECT_EQ(quantile(v, 0.6), 3.0);       // rank round(2.4) = 2
  EXPECT_EQ(quantile({1, 2}, 0.5), 2.0);  // rank round(0.5) = 1: halves round away from zero
}

TEST(Wilson, KnownValues) {
  Interval ci = wilson(18, 20);
  EXPECT_NEAR(ci.low, 0.699, 5e-4);
  EXPECT_NEAR(ci.high, 0.972, 5e-4);
  ci = wilson(2, 10);
  EXPECT_NEAR(ci.low, 0.0567, 5e-4);
  EXPECT_NEAR(ci.high, 0.5098, 5e-4);
  ci = wilson(5, 20);
  EXPECT_NEAR(ci.low, 0.1119, 5e-4);
  EXPECT_NEAR(ci.high, 0.4687, 5e-4);
  ci = wilson(50, 100);
  EXPECT_NEAR(ci.low, 0.4038, 5e-4);
  EXPECT_NEAR(ci.high, 0.5962, 5e-4);
}

TEST(Wilson, Edges) {
  Interval ci = wilson(0, 20);
  EXPECT_DOUBLE_EQ(ci.low, 0.0);
  EXPECT_NEAR(ci.high, 0.1611, 5e-4);
  ci = wilson(20, 20);
  EXPECT_NEAR(ci.low, 0.8389, 5e-4);
  EXPECT_DOUBLE_EQ(ci.high, 1.0);
  ci = wilson(0, 0);
  EXPECT_DOUBLE_EQ(ci.low, 0.0);
  EXPECT_DOUBLE_EQ(ci.high, 1.0);
  ci = wilson(18, 20, 2.576);  // 99%
  EXPECT_LT(ci.low, wilson(18, 20).low);
  EXPECT_GT(ci.high, wilson(18, 20).high);
}

TEST(BinomialBand, AgreesWithWilsonContainment) {
  for (int n : {10, 20, 37, 100}) {
    for (double p : {0.0, 0.05, 0.2, 0.5, 0.7, 0.9, 1.0}) {
      for (int k = 0; k <= n; ++k) {
        const Interval ci = wilson(k, n);
        const bool contains = ci.low <= p + 1e-9 && p <= ci.high + 1e-9;
        EXPECT_EQ(withinBinomialBand(k, n, p), contains) << k << "/" << n << " p=" << p;
      }
    }
  }
}

TEST(BinomialBand, RegressionChecks) {
  EXPECT_TRUE(withinBinomialBand(18, 20, 0.9));
  EXPECT_TRUE(withinBinomialBand(16, 20, 0.9));
  EXPECT_FALSE(withinBinomialBand(15, 20, 0.9));  // 15/20: Wilson [0.531, 0.888]
  EXPECT_FALSE(withinBinomialBand(10, 20, 0.9));
  EXPECT_FALSE(withinBinomialBand(21, 20, 0.9));
  EXPECT_TRUE(withinBinomialBand(0, 20, 0.0));
  EXPECT_FALSE(withinBinomialBand(1, 20, 0.0));
  const CountBand band = binomialBand(20, 0.9);
  EXPECT_EQ(band.low, 16);
  EXPECT_EQ(band.high, 20);
  EXPECT_TRUE(withinBinomialBand(0, 0, 0.5));
}

// Fisher's exact test against the textbook tables (R: fisher.test, two-sided).
TEST(FisherExact, KnownValues) {
  // The lady tasting tea: 3 of 4 against 1 of 4.
  EXPECT_NEAR(fisherExactP(3, 4, 1, 4), 0.4857143, 1e-6);
  // matrix(c(1, 11, 9, 3), 2): 1 of 10 against 11 of 14.
  EXPECT_NEAR(fisherExactP(1, 10, 11, 14), 0.0027595, 1e-6);
  // Symmetric in the samples, 1 for identical rates, and exactly 1 at the extremes' margin.
  EXPECT_NEAR(fisherExactP(11, 14, 1, 10), fisherExactP(1, 10, 11, 14), 1e-12);
  EXPECT_NEAR(fisherExactP(10, 20, 50, 100), 1.0, 1e-9);
  EXPECT_NEAR(fisherExactP(0, 6, 0, 100), 1.0, 1e-12);
}

// The band derives from both sample sizes: a larger test sample or reference narrows it.
TEST(TwoSampleBand, NarrowsWithEitherSampleSize) {
  const CountBand b20 = twoSampleBand(85, 100, 20, 0.01);
  EXPECT_EQ(b20.low, 12);
  EXPECT_EQ(b20.high, 20);
  const CountBand b6 = twoSampleBand(85, 100, 6, 0.01);
  EXPECT_EQ(b6.low, 3);
  EXPECT_EQ(b6.high, 6);
  // 17 of 20 as the reference instead of 85 of 100: the same rate, a wider band.
  EXPECT_LT(twoSampleBand(17, 20, 20, 0.01).low, b20.low);
  // Every count in the band passes the test, the ones outside fail it.
  for (int k = 0; k <= 20; ++k) {
    EXPECT_EQ(consistentWithReference(k, 20, 85, 100, 0.01), k >= b20.low && k <= b20.high) << k;
  }
}

// The regression check fails when a row's success rate has moved: a deliberately wrong count
// (the 85 % row at 8 of 20, the 20 % row at 12 of 20) is outside the band; the right one is in.
TEST(TwoSampleBand, AShiftedRowFails) {
  EXPECT_TRUE(consistentWithReference(17, 20, 85, 100, 0.01));
  EXPECT_FALSE(consistentWithReference(8, 20, 85, 100, 0.01));
  EXPECT_TRUE(consistentWithReference(4, 20, 20, 100, 0.01));
  EXPECT_FALSE(consistentWithReference(12, 20, 20, 100, 0.01));
  EXPECT_FALSE(consistentWithReference(21, 20, 85, 100, 0.01));
  EXPECT_FALSE(consistentWithReference(-1, 20, 85, 100, 0.01));
}

}  // namespace
}  // namespace needlebench::reports
