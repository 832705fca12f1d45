// hitf_stats: the statistics every table of the harness is computed with: means with confidence
// intervals, quantiles, and paired differences. One definition of each, tested against known values.
// Pure functions of their inputs (no state, no RNG); thread-safe.
#pragma once

#include <cstddef>
#include <optional>
#include <vector>

namespace hitf::stats {

/// The two-sided 95 % quantile of the standard normal distribution, as the tables use it.
constexpr double kNormal95 = 1.96;

/// The arithmetic mean; 0 for no values.
double Mean(const std::vector<double>& values);

/// The sample variance (divisor n - 1, computed in two passes); 0 for fewer than two values.
double SampleVariance(const std::vector<double>& values);

/// The q-quantile (q in [0, 1]) by linear interpolation between order statistics (Hyndman and
/// Fan's type 7, NumPy's and R's default); 0 for no values. q outside [0, 1] is clamped.
double Quantile(std::vector<double> values, double q);

/// The q-quantile by nearest rank: the order statistic at round(q * (n - 1)), always one of the
/// values (the studies' figures: a frame count stays a whole number); 0 for none.
double NearestRankQuantile(std::vector<double> values, double q);

/// The median: Quantile(values, 0.5) (the mean of the middle two for an even count); 0 for none.
double Median(std::vector<double> values);

/// A mean with its 95 % confidence interval by the normal approximation, treating the values as
/// independent draws: half-width kNormal95 * sqrt(variance / n). `ci95_half` is 0 for one value.
struct MeanEstimate {
  size_t n = 0;
  double mean = 0;
  double ci95_half = 0;
};
/// The mean of `values` with its normal-approximation interval.
MeanEstimate EstimateMean(const std::vector<double>& values);

/// A paired difference (after - before, per paired point): its mean, the 95 % interval of the mean
/// (absent with fewer than two pairs) and whether that interval excludes zero.
struct PairedDifference {
  size_t n = 0;
  double mean = 0;
  std::optional<double> ci95_half;
  bool beyond_ci = false;
};
/// The paired difference of per-point differences `differences` (already after - before).
PairedDifference EstimatePairedDifference(const std::vector<double>& differences);

/// The one-sided 95 % upper confidence bound of a rate seen as `k` events in `n` trials, by the
/// exact binomial (Clopper-Pearson) rule: the p at which k or fewer events have probability 0.05
/// (about 3 / n for k = 0, "the rule of three"). In [0, 1]; 1 for n = 0. Treats the trials as
/// independent.
double BinomialUpper95(long long k, long long n);

}  // namespace hitf::stats
