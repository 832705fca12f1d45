// The statistics against values computed by hand and by NumPy / R (type 7 quantiles).
#include "stats/stats.h"

#include <cmath>

#include <gtest/gtest.h>

namespace hitf::stats {
namespace {

TEST(Stats, MeanAndSampleVarianceOfKnownValues) {
  EXPECT_EQ(Mean({}), 0);
  EXPECT_DOUBLE_EQ(Mean({2, 4, 4, 4, 5, 5, 7, 9}), 5);
  EXPECT_EQ(SampleVariance({3}), 0);
  // sum of squares about the mean 5 is 32; over n - 1 = 7
  EXPECT_DOUBLE_EQ(SampleVariance({2, 4, 4, 4, 5, 5, 7, 9}), 32.0 / 7);
}

TEST(Stats, QuantilesInterpolateBetweenOrderStatistics) {
  const std::vector<double> v = {15, 20, 35, 40, 50};  // order does not matter below
  EXPECT_EQ(Quantile({}, 0.5), 0);
  EXPECT_DOUBLE_EQ(Quantile(v, 0), 15);
  EXPECT_DOUBLE_EQ(Quantile(v, 1), 50);
  EXPECT_DOUBLE_EQ(Quantile(v, 0.4), 29);    // numpy.quantile([15,20,35,40,50], 0.4) = 29.0
  EXPECT_DOUBLE_EQ(Quantile({50, 15, 40, 20, 35}, 0.95), 48);  // position 3.8: 40 * 0.2 + 50 * 0.8
  EXPECT_DOUBLE_EQ(Quantile(v, -1), 15);     // clamped
  EXPECT_DOUBLE_EQ(Quantile(v, 2), 50);
  // nearest rank: the order statistic at round(q (n - 1)), never between two
  EXPECT_EQ(NearestRankQuantile({}, 0.9), 0);
  EXPECT_DOUBLE_EQ(NearestRankQuantile(v, 0.4), 35);   // round(1.6) = 2
  EXPECT_DOUBLE_EQ(NearestRankQuantile(v, 0.95), 50);  // round(3.8) = 4
  EXPECT_DOUBLE_EQ(NearestRankQuantile(v, 0.3), 20);   // round(1.2) = 1
  EXPECT_DOUBLE_EQ(Median({1, 3, 2, 4}), 2.5);
  EXPECT_DOUBLE_EQ(Median({7}), 7);
}

TEST(Stats, MeanEstimateHasTheNormalInterval) {
  const MeanEstimate none = EstimateMean({});
  EXPECT_EQ(none.n, 0u);
  const MeanEstimate one = EstimateMean({4});
  EXPECT_EQ(one.n, 1u);
  EXPECT_EQ(one.mean, 4);
  EXPECT_EQ(one.ci95_half, 0);
  const MeanEstimate e = EstimateMean({2, 4, 4, 4, 5, 5, 7, 9});
  EXPECT_DOUBLE_EQ(e.mean, 5);
  EXPECT_NEAR(e.ci95_half, 1.96 * std::sqrt(32.0 / 7 / 8), 1e-12);  // 1.4816...
  EXPECT_NEAR(e.ci95_half, 1.48162, 1e-5);
}

TEST(Stats, PairedDifferenceSaysWhetherItsIntervalExcludesZero) {
  EXPECT_EQ(EstimatePairedDifference({}).n, 0u);
  const PairedDifference one = EstimatePairedDifference({20});
  EXPECT_EQ(one.mean, 20);
  EXPECT_FALSE(one.ci95_half.has_value());
  EXPECT_FALSE(one.beyond_ci);
  // all differences positive and tight: the interval lies above zero
  const PairedDifference up = EstimatePairedDifference({20, 20, 40, 20});
  EXPECT_DOUBLE_EQ(up.mean, 25);
  ASSERT_TRUE(up.ci95_half.has_value());
  EXPECT_NEAR(*up.ci95_half, 1.96 * std::sqrt(100.0 / 4), 1e-12);  // variance 100, n 4: 9.8
  EXPECT_TRUE(up.beyond_ci);
  // differences that cancel: zero lies inside
  const PairedDifference flat = EstimatePairedDifference({20, -20, 40, -40});
  EXPECT_DOUBLE_EQ(flat.mean, 0);
  EXPECT_FALSE(flat.beyond_ci);
}

TEST(Stats, BinomialUpperBoundsMatchTheExactRule) {
  // k = 0: 1 - 0.05^(1/n) (about 3 / n)
  EXPECT_NEAR(BinomialUpper95(0, 5000), 1 - std::pow(0.05, 1.0 / 5000), 1e-9);
  EXPECT_NEAR(BinomialUpper95(0, 100), 0.0295130, 1e-6);
  // scipy.stats.beta.ppf(0.95, 3, 98) = 0.061619: the one-sided Clopper-Pearson bound for 2 of 100
  EXPECT_NEAR(BinomialUpper95(2, 100), 0.061619, 1e-5);
  EXPECT_EQ(BinomialUpper95(0, 0), 1.0);
  EXPECT_EQ(BinomialUpper95(7, 7), 1.0);
  EXPECT_GT(BinomialUpper95(10, 1000), 0.01);
}

}  // namespace
}  // namespace hitf::stats
