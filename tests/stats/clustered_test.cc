// The clustered statistics: the bootstrap's coverage on data with known clustering, the sign-flip
// test on known cases, and the power estimate against its closed form.
#include "stats/clustered.h"

#include <cmath>
#include <random>
#include <string>

#include <gtest/gtest.h>

#include "stats/stats.h"

namespace hitf::stats {
namespace {

// 17 users x 3 trials x 3 decisions, as the main job's split of users: a user effect (sd 0.6), a
// trial effect within the user (sd 0.3) and a decision's own noise (sd 1), around `mean`
ClusteredSample SimulatedBenchmark(std::mt19937_64& rng, double mean, std::vector<double>* flat = nullptr) {
  std::normal_distribution<double> user(0, 0.6), trial(0, 0.3), noise(0, 1.0);
  ClusteredSample s;
  for (int u = 0; u < 17; ++u) {
    const double ue = user(rng);
    for (int t = 0; t < 3; ++t) {
      const double te = trial(rng);
      for (int d = 0; d < 3; ++d) {
        const double v = mean + ue + te + noise(rng);
        s.Add(v, "user" + std::to_string(u), "trial" + std::to_string(t));
        if (flat) flat->push_back(v);
      }
    }
  }
  return s;
}

TEST(ClusteredStats, TheClusteredIntervalCoversTheTrueMeanAndTheIndependentOneDoesNot) {
  std::mt19937_64 rng(7);
  const double truth = 3.2;
  int clustered = 0, independent = 0;
  const int repetitions = 1000;
  BootstrapOptions options;
  options.resamples = 1000;
  for (int r = 0; r < repetitions; ++r) {
    std::vector<double> flat;
    const ClusteredSample s = SimulatedBenchmark(rng, truth, &flat);
    options.seed = uint64_t(r) + 1;
    const ClusteredInterval ci = BootstrapMean(s, options);
    ASSERT_TRUE(ci.low && ci.high);
    clustered += *ci.low <= truth && truth <= *ci.high;
    const MeanEstimate e = EstimateMean(flat);
    independent += std::abs(e.mean - truth) <= e.ci95_half;
  }
  const double clustered_pct = 100.0 * clustered / repetitions, independent_pct = 100.0 * independent / repetitions;
  EXPECT_GE(clustered_pct, 93.0);
  EXPECT_LE(clustered_pct, 97.0);
  // the independent interval ignores that the users' and trials' effects are shared
  EXPECT_LT(independent_pct, clustered_pct - 10) << independent_pct;
  std::printf("coverage of the true mean: clustered %.1f %%, independent %.1f %%\n", clustered_pct, independent_pct);
}

TEST(ClusteredStats, TheBootstrapIsDeterministicAndNeedsTwoClusters) {
  std::mt19937_64 rng(3);
  const ClusteredSample s = SimulatedBenchmark(rng, 1.0);
  const ClusteredInterval a = BootstrapMean(s), b = BootstrapMean(s);
  ASSERT_TRUE(a.low && b.low);
  EXPECT_EQ(*a.low, *b.low);
  EXPECT_EQ(*a.high, *b.high);
  EXPECT_EQ(a.n, 153u);
  EXPECT_EQ(a.clusters, 17u);
  EXPECT_LT(*a.low, a.mean);
  EXPECT_GT(*a.high, a.mean);
  BootstrapOptions other;
  other.seed = 99;
  EXPECT_NE(*BootstrapMean(s, other).low, *a.low);
  // one user with one trial: no interval; one user with two trials: the trials are resampled
  ClusteredSample one;
  one.Add(1, "u", "t0");
  one.Add(2, "u", "t0");
  EXPECT_FALSE(BootstrapMean(one).low.has_value());
  one.Add(5, "u", "t1");
  const ClusteredInterval two = BootstrapMean(one);
  ASSERT_TRUE(two.low.has_value());
  EXPECT_DOUBLE_EQ(two.mean, 8.0 / 3);
  EXPECT_GE(*two.low, 1.5 - 1e-12);  // the lowest resample: trial t0 twice
  EXPECT_LE(*two.high, 5.0 + 1e-12);
  EXPECT_FALSE(BootstrapMean(ClusteredSample{}).low.has_value());
}

TEST(ClusteredStats, TheSignFlipTestOnKnownCases) {
  // no difference at all: p = 1
  ClusteredSample zero;
  for (int u = 0; u < 6; ++u) zero.Add(0.0, "u" + std::to_string(u), "t");
  EXPECT_EQ(SignFlipPValue(zero), 1.0);
  EXPECT_EQ(SignFlipPValue(ClusteredSample{}), 1.0);
  // five users all better by 1: only the two all-same-sign flips are as extreme, of 2^5
  ClusteredSample better;
  for (int u = 0; u < 5; ++u) better.Add(1.0, "u" + std::to_string(u), "t");
  EXPECT_DOUBLE_EQ(SignFlipPValue(better), 2.0 / 32);
  // many decisions of one user do not make a claim: one cluster, p = 1
  ClusteredSample one_user;
  for (int d = 0; d < 50; ++d) one_user.Add(1.0, "u", "t" + std::to_string(d));
  EXPECT_EQ(SignFlipPValue(one_user), 1.0);
  // beyond 20 users the flips are drawn: 30 users all better, p near its floor 1 / 20001
  ClusteredSample many;
  for (int u = 0; u < 30; ++u) many.Add(1.0, "u" + std::to_string(u), "t");
  EXPECT_LT(SignFlipPValue(many), 1e-3);
  // a symmetric mix is not significant
  ClusteredSample mixed;
  for (int u = 0; u < 10; ++u) mixed.Add(u % 2 ? 1.0 : -1.0, "u" + std::to_string(u), "t");
  EXPECT_EQ(SignFlipPValue(mixed), 1.0);
}

TEST(ClusteredStats, RunsNeededFollowTheVarianceComponents) {
  EXPECT_NEAR(NormalQuantile(0.975), 1.959964, 1e-5);
  EXPECT_NEAR(NormalQuantile(0.8), 0.841621, 1e-5);
  EXPECT_NEAR(NormalQuantile(0.5), 0.0, 1e-12);
  // 4 users, 2 trials each of one decision: user means 0, 2, 4, 6 (+-1 between their trials)
  ClusteredSample s;
  for (int u = 0; u < 4; ++u) {
    s.Add(2.0 * u - 1, "u" + std::to_string(u), "a");
    s.Add(2.0 * u + 1, "u" + std::to_string(u), "b");
  }
  const auto r = EstimateRunsNeeded(s, 10.0);
  ASSERT_TRUE(r.has_value());
  EXPECT_DOUBLE_EQ(r->within_cluster_variance, 2.0);                  // (1 + 1) per user over 1 df
  EXPECT_NEAR(r->between_cluster_variance, 20.0 / 3 - 2.0 / 2, 1e-12);  // var(0, 2, 4, 6) - W / T
  const double z = NormalQuantile(0.975) + NormalQuantile(0.8), target = (10 / z) * (10 / z);
  ASSERT_TRUE(r->trials_per_cluster_needed.has_value());
  EXPECT_DOUBLE_EQ(*r->trials_per_cluster_needed, std::max(1.0, std::ceil(2.0 / (4 * target - r->between_cluster_variance))));
  // a difference too small for these users: no number of trials is enough, more users are
  const auto small = EstimateRunsNeeded(s, 0.5);
  ASSERT_TRUE(small.has_value());
  EXPECT_FALSE(small->trials_per_cluster_needed.has_value());
  EXPECT_GT(*small->clusters_needed, 4.0);
  EXPECT_FALSE(EstimateRunsNeeded(s, 0).has_value());
}

}  // namespace
}  // namespace hitf::stats
