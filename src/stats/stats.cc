#include "stats/stats.h"

#include <algorithm>
#include <cmath>

namespace hitf::stats {

double Mean(const std::vector<double>& values) {
  if (values.empty()) return 0;
  double sum = 0;
  for (double v : values) sum += v;
  return sum / double(values.size());
}

double SampleVariance(const std::vector<double>& values) {
  if (values.size() < 2) return 0;
  const double mean = Mean(values);
  double squares = 0;
  for (double v : values) squares += (v - mean) * (v - mean);
  return squares / double(values.size() - 1);
}

double Quantile(std::vector<double> values, double q) {
  if (values.empty()) return 0;
  std::sort(values.begin(), values.end());
  const double position = std::clamp(q, 0.0, 1.0) * double(values.size() - 1);
  const size_t below = size_t(position);
  const double fraction = position - double(below);
  if (below + 1 >= values.size()) return values.back();
  return values[below] * (1 - fraction) + values[below + 1] * fraction;
}

double NearestRankQuantile(std::vector<double> values, double q) {
  if (values.empty()) return 0;
  std::sort(values.begin(), values.end());
  return values[std::min(values.size() - 1, size_t(std::clamp(q, 0.0, 1.0) * double(values.size() - 1) + 0.5))];
}

double Median(std::vector<double> values) { return Quantile(std::move(values), 0.5); }

MeanEstimate EstimateMean(const std::vector<double>& values) {
  MeanEstimate e;
  e.n = values.size();
  if (values.empty()) return e;
  e.mean = Mean(values);
  e.ci95_half = kNormal95 * std::sqrt(SampleVariance(values) / double(values.size()));
  return e;
}

PairedDifference EstimatePairedDifference(const std::vector<double>& differences) {
  PairedDifference d;
  d.n = differences.size();
  if (differences.empty()) return d;
  d.mean = Mean(differences);
  if (differences.size() < 2) return d;
  d.ci95_half = kNormal95 * std::sqrt(SampleVariance(differences) / double(differences.size()));
  d.beyond_ci = d.mean - *d.ci95_half > 0 || d.mean + *d.ci95_half < 0;
  return d;
}

namespace {
// P(X <= k) for X ~ Binomial(n, p), summed in log space
double BinomialCdf(long long k, long long n, double p) {
  if (p <= 0) return 1;
  if (p >= 1) return k >= n ? 1 : 0;
  double sum = 0;
  const double lp = std::log(p), lq = std::log1p(-p);
  for (long long i = 0; i <= k && i <= n; ++i) {
    sum += std::exp(std::lgamma(double(n) + 1) - std::lgamma(double(i) + 1) - std::lgamma(double(n - i) + 1) + double(i) * lp + double(n - i) * lq);
  }
  return std::min(1.0, sum);
}
}  // namespace

double BinomialUpper95(long long k, long long n) {
  if (n <= 0 || k >= n) return 1;
  k = std::max(0LL, k);
  double lo = double(k) / double(n), hi = 1;
  for (int i = 0; i < 100; ++i) {  // the CDF falls with p: find where it crosses 0.05
    const double mid = 0.5 * (lo + hi);
    (BinomialCdf(k, n, mid) > 0.05 ? lo : hi) = mid;
  }
  return hi;
}

}  // namespace hitf::stats
