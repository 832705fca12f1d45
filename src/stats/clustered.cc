#include "stats/clustered.h"

#include <algorithm>
#include <cmath>
#include <random>

#include "stats/stats.h"

namespace hitf::stats {
namespace {

// an index in [0, n) from one 64-bit draw (the same on every platform, unlike the standard
// library's distributions)
size_t Draw(std::mt19937_64& rng, size_t n) { return size_t((static_cast<unsigned __int128>(rng()) * n) >> 64); }

struct TrialSums {
  std::vector<std::vector<double>> sum;  // [cluster][trial]
  std::vector<std::vector<double>> count;
};

TrialSums SumsOf(const ClusteredSample& sample) {
  TrialSums t;
  for (const auto& cluster : sample.grouped()) {
    auto& s = t.sum.emplace_back();
    auto& c = t.count.emplace_back();
    for (const auto& trial : cluster) {
      double total = 0;
      for (double v : trial) total += v;
      s.push_back(total);
      c.push_back(double(trial.size()));
    }
  }
  return t;
}

}  // namespace

void ClusteredSample::Add(double value, const std::string& cluster, const std::string& subcluster) {
  size_t k = size_t(std::find(cluster_names_.begin(), cluster_names_.end(), cluster) - cluster_names_.begin());
  if (k == cluster_names_.size()) {
    cluster_names_.push_back(cluster);
    trial_names_.emplace_back();
    clusters_.emplace_back();
  }
  auto& names = trial_names_[k];
  size_t t = size_t(std::find(names.begin(), names.end(), subcluster) - names.begin());
  if (t == names.size()) {
    names.push_back(subcluster);
    clusters_[k].emplace_back();
  }
  clusters_[k][t].push_back(value);
  ++count_;
}

double ClusteredSample::Mean() const {
  if (!count_) return 0;
  double sum = 0;
  for (const auto& cluster : clusters_) {
    for (const auto& trial : cluster) {
      for (double v : trial) sum += v;
    }
  }
  return sum / double(count_);
}

ClusteredInterval BootstrapMean(const ClusteredSample& sample, const BootstrapOptions& options) {
  ClusteredInterval out;
  out.n = sample.size();
  out.clusters = sample.clusters();
  out.mean = sample.Mean();
  const bool one_user = sample.clusters() == 1 && sample.grouped()[0].size() >= 2;
  if (options.resamples < 2 || (sample.clusters() < 2 && !one_user)) return out;
  const TrialSums sums = SumsOf(sample);
  std::mt19937_64 rng(options.seed);
  std::vector<double> means;
  means.reserve(size_t(options.resamples));
  const size_t clusters = sums.sum.size();
  for (int b = 0; b < options.resamples; ++b) {
    double total = 0, count = 0;
    for (size_t c = 0; c < clusters; ++c) {
      const size_t k = one_user ? 0 : Draw(rng, clusters);
      const size_t trials = sums.sum[k].size();
      for (size_t t = 0; t < trials; ++t) {
        const size_t j = Draw(rng, trials);
        total += sums.sum[k][j];
        count += sums.count[k][j];
      }
    }
    means.push_back(count > 0 ? total / count : 0.0);
  }
  out.low = Quantile(means, 0.025);
  out.high = Quantile(means, 0.975);
  return out;
}

double SignFlipPValue(const ClusteredSample& differences, uint64_t seed, int monte_carlo_flips) {
  std::vector<double> sums;
  double scale = 0;
  for (const auto& cluster : differences.grouped()) {
    double s = 0;
    for (const auto& trial : cluster) {
      for (double v : trial) s += v;
    }
    sums.push_back(s);
    scale += std::abs(s);
  }
  double observed = 0;
  for (double s : sums) observed += s;
  observed = std::abs(observed);
  if (sums.empty() || scale == 0) return 1.0;
  const double tie = 1e-9 * scale;  // sums equal up to rounding count as at least as extreme
  const size_t n = sums.size();
  if (n <= 20) {
    const uint64_t flips = uint64_t(1) << n;
    uint64_t extreme = 0;
    for (uint64_t mask = 0; mask < flips; ++mask) {
      double t = 0;
      for (size_t k = 0; k < n; ++k) t += (mask >> k & 1) ? -sums[k] : sums[k];
      extreme += std::abs(t) >= observed - tie;
    }
    return double(extreme) / double(flips);
  }
  std::mt19937_64 rng(seed);
  int extreme = 1;  // the observed assignment
  for (int f = 0; f < monte_carlo_flips; ++f) {
    double t = 0;
    for (size_t k = 0; k < n; ++k) t += (rng() >> 63) ? -sums[k] : sums[k];
    extreme += std::abs(t) >= observed - tie;
  }
  return double(extreme) / double(monte_carlo_flips + 1);
}

double NormalQuantile(double p) {
  // bisection on the normal CDF, 0.5 erfc(-x / sqrt 2): 80 halvings of [-40, 40] reach double precision
  double lo = -40, hi = 40;
  for (int i = 0; i < 80; ++i) {
    const double mid = 0.5 * (lo + hi);
    (0.5 * std::erfc(-mid / std::sqrt(2.0)) < p ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

std::optional<RunsNeeded> EstimateRunsNeeded(const ClusteredSample& differences, double detect, double alpha, double power) {
  if (differences.clusters() < 2 || !(detect > 0) || !(alpha > 0 && alpha < 1) || !(power > 0 && power < 1)) return std::nullopt;
  RunsNeeded r;
  r.detect = detect, r.alpha = alpha, r.power = power;
  r.clusters = differences.clusters();
  std::vector<double> cluster_means;
  double within_squares = 0, within_df = 0, trials = 0;
  for (const auto& cluster : differences.grouped()) {
    std::vector<double> trial_means;
    for (const auto& trial : cluster) trial_means.push_back(Mean(trial));
    const double m = Mean(trial_means);
    cluster_means.push_back(m);
    for (double t : trial_means) within_squares += (t - m) * (t - m);
    within_df += double(trial_means.size()) - 1;
    trials += double(trial_means.size());
  }
  const double c = double(r.clusters);
  r.trials_per_cluster = trials / c;
  r.within_cluster_variance = within_df > 0 ? within_squares / within_df : 0.0;
  r.between_cluster_variance = std::max(0.0, SampleVariance(cluster_means) - r.within_cluster_variance / r.trials_per_cluster);
  const double z = NormalQuantile(1 - alpha / 2) + NormalQuantile(power);
  const double target = (detect / z) * (detect / z);  // the standard error squared the claim needs
  const double b = r.between_cluster_variance, w = r.within_cluster_variance;
  if (c * target > b) r.trials_per_cluster_needed = std::max(1.0, std::ceil(w / (c * target - b)));
  r.clusters_needed = std::max(2.0, std::ceil((b + w / r.trials_per_cluster) / target));
  return r;
}

}  // namespace hitf::stats
