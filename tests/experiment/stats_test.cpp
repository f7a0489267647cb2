#include "experiment/stats.hpp"

#include <gtest/gtest.h>

namespace needlebench::experiment {
namespace {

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

}  // namespace
}  // namespace needlebench::experiment
