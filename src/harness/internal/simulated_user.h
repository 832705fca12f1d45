// The simulated users as actors: every step of a script but the system's own (tidy) is a user
// acting on the world, in simulated time, by their hidden rules. One handler per StepKind.
#pragma once

#include <optional>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "harness/internal/episode_state.h"
#include "harness/internal/sensing.h"

namespace hitf::harness::internal {

/// The people of one run. Each visit (arrive, swap) draws from its own stream, so what a user does
/// does not depend on earlier steps' draws. Not thread-safe; one per run.
class SimulatedUsers {
 public:
  SimulatedUsers(EpisodeState& state, Sensing& sensing);

  /// Acts out step `index` of the script (any kind but kTidy, which the decision loop does):
  /// InputError-free, the script was validated when it was read.
  void Act(int index, const EpisodeStep& step);

 private:
  using Obstacles = std::vector<std::pair<std::string, sim::Footprint>>;
  struct Spot {
    Eigen::Vector2d xy;
    double yaw;
  };

  void Arrive(int index, const EpisodeStep& step);
  void Swap(int index, const EpisodeStep& step);
  void Leave();
  void Arrange(const EpisodeStep& step);
  void Correct();
  void Clear();
  void Scatter(const EpisodeStep& step);
  void Add(const EpisodeStep& step);
  void Remove(const EpisodeStep& step);
  void Lighting(const EpisodeStep& step);

  bool FreeAt(const std::string& name, const Eigen::Vector2d& xy, double yaw, const Obstacles& others) const;
  std::optional<Spot> SpotInRegion(const std::string& name, char region, double jitter);
  std::optional<Spot> SpotAnywhere(const std::string& name);
  double Yaw();
  std::vector<std::string> OnDesk() const;
  bool PutInPlace(const UserProfile& u, const std::string& name);

  EpisodeState& s_;
  Sensing& sensing_;
  std::mt19937_64 rng_;
};

}  // namespace hitf::harness::internal
