// hitf_stats: statistics of values that cluster, as a benchmark's decisions do: by user, then by
// trial within the user. A cluster bootstrap for confidence intervals, a sign-flip permutation test
// over clusters for paired differences, and how many trials a claim needs. Deterministic: every
// random draw comes from the seed the options carry; thread-safe (no state).
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace hitf::stats {

/// Values grouped by their top-level cluster (a user) and their cluster within it (a trial: one
/// episode, seed and lighting of that user). Built with Add; the order of clusters is the order
/// of their first value, so that the same values give the same draws.
class ClusteredSample {
 public:
  /// Adds one value of `cluster` / `subcluster` (names only group; they are not kept in results).
  void Add(double value, const std::string& cluster, const std::string& subcluster);

  size_t size() const { return count_; }
  size_t clusters() const { return clusters_.size(); }
  bool empty() const { return count_ == 0; }
  /// The mean over all values (each value weighs the same); 0 when empty.
  double Mean() const;

  /// The values of one trial, and the trials of one cluster.
  using Trial = std::vector<double>;
  using Cluster = std::vector<Trial>;
  const std::vector<Cluster>& grouped() const { return clusters_; }

 private:
  std::vector<Cluster> clusters_;
  std::vector<std::string> cluster_names_;
  std::vector<std::vector<std::string>> trial_names_;
  size_t count_ = 0;
};

/// How a bootstrap draws: its seed and how many resamples it makes (both are recorded in every
/// summary that uses them).
struct BootstrapOptions {
  uint64_t seed = 20261222;
  int resamples = 2000;
};

/// A mean with its 95 % interval from a bootstrap: the percentile interval [low, high] of the mean
/// over resamples. Absent with fewer than two clusters (one user says nothing about others).
struct ClusteredInterval {
  size_t n = 0, clusters = 0;
  double mean = 0;
  std::optional<double> low, high;
  /// Whether the interval excludes zero (for a difference).
  bool ExcludesZero() const { return low && high && (*low > 0 || *high < 0); }
};

/// The two-stage cluster bootstrap: each resample draws clusters with replacement, then, within
/// each drawn cluster, its trials with replacement, and takes the mean of every value they hold.
/// With one cluster it resamples that cluster's trials (the interval of one user's own figure).
ClusteredInterval BootstrapMean(const ClusteredSample& sample, const BootstrapOptions& options = {});

/// The two-sided p-value of "the paired differences have mean 0" by flipping the sign of each
/// cluster's differences together: exact over all 2^clusters flips up to 20 clusters, otherwise
/// from `monte_carlo_flips` seeded draws (the observed one counted). 1 when every difference is 0,
/// and for an empty sample.
double SignFlipPValue(const ClusteredSample& differences, uint64_t seed = 20261222, int monte_carlo_flips = 20000);

/// How many trials a paired difference of `detect` (in the sample's units) needs to be found at
/// `power` with a two-sided test at `alpha`, from the variance the sample shows: between clusters
/// (of their means, less what their trials add) and between trials within clusters. The standard
/// error of the mean difference is modelled as sqrt(between / C + within / (C * T)) for C clusters
/// of T trials each.
struct RunsNeeded {
  double detect = 0, alpha = 0.05, power = 0.8;
  size_t clusters = 0;                 // C in the sample
  double trials_per_cluster = 0;       // T in the sample (mean)
  double between_cluster_variance = 0; // of cluster means, net of trial noise
  double within_cluster_variance = 0;  // of trial means around their cluster's mean
  /// Trials per cluster the claim needs with the sample's clusters; absent when no number of
  /// trials is enough (the clusters differ too much: more clusters are needed).
  std::optional<double> trials_per_cluster_needed;
  /// Clusters the claim needs at the sample's trials per cluster.
  std::optional<double> clusters_needed;
};
/// The runs a difference of `detect` needs (see RunsNeeded); nothing is needed beyond 2 clusters
/// of 1 trial when the sample shows no variance. Needs at least two clusters for the estimate.
std::optional<RunsNeeded> EstimateRunsNeeded(const ClusteredSample& differences, double detect, double alpha = 0.05,
                                             double power = 0.8);

/// The standard normal's quantile function (for power calculations), p in (0, 1).
double NormalQuantile(double p);

}  // namespace hitf::stats
