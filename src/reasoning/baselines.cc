// The benchmark's baselines: the oracle ceiling (the user's hidden rules, handed over by the
// harness), the seeded random floor and the majority location. They answer through the same
// Reasoner interface and three-line contract as every policy, and see only VisibleQuery's view.
#include <algorithm>
#include <chrono>
#include <random>

#include "reasoning/reasoning.h"

namespace hitf::reasoning {
namespace {

using Clock = std::chrono::steady_clock;

// a decision at `location`, next to the first visible desk object there (if any)
PlacementDecision DecisionAt(std::string_view backend, const PlacementQuery& visible, const std::string& location,
                             const std::string& analysis, const std::string& rationale, Clock::time_point start) {
  PlacementDecision d;
  d.backend = std::string(backend);
  d.location = location;
  for (const auto& a : Anchors(visible)) {
    if (a.location == location) {
      d.next_to = a.name;
      break;
    }
  }
  d.analysis = analysis;
  d.rationale = rationale;
  d.answer_text = "1. Analysis: " + analysis + "\n2. Recommendation: place next to " + (d.next_to.empty() ? location : d.next_to) +
                  "\n3. Rationale: " + rationale;
  d.latency_ms = std::chrono::duration<double, std::milli>(Clock::now() - start).count();
  return d;
}

PlacementDecision Failed(std::string_view backend, std::string error, Clock::time_point start) {
  PlacementDecision d;
  d.backend = std::string(backend);
  d.error = std::move(error);
  d.latency_ms = std::chrono::duration<double, std::milli>(Clock::now() - start).count();
  return d;
}

// the locations a baseline may choose: the candidates, else where visible objects are
std::vector<std::string> ChoosableLocations(const PlacementQuery& visible) {
  if (!visible.candidates.empty()) return visible.candidates;
  std::vector<std::string> out;
  for (const auto* list : {&visible.current_objects, &visible.history}) {
    for (const auto& o : *list) {
      if (!o.location.empty() && std::find(out.begin(), out.end(), o.location) == out.end()) out.push_back(o.location);
    }
  }
  std::sort(out.begin(), out.end());
  return out;
}

class OracleReasoner : public Reasoner {
 public:
  explicit OracleReasoner(GroundTruthFn truth) : truth_(std::move(truth)) {}
  std::string_view name() const override { return "oracle"; }
  PlacementDecision Decide(const PlacementQuery& query, AblationConfig config) override {
    const auto start = Clock::now();
    const auto truth = truth_ ? truth_(query) : std::nullopt;
    if (!truth) return Failed(name(), "the oracle has no ground truth for '" + query.new_object.name + "'", start);
    return DecisionAt(name(), VisibleQuery(query, config), *truth, "the user's own rules (ground truth)",
                      "this is where the user wants it", start);
  }

 private:
  GroundTruthFn truth_;
};

class RandomReasoner : public Reasoner {
 public:
  explicit RandomReasoner(uint64_t seed) : rng_(seed) {}
  std::string_view name() const override { return "random"; }
  PlacementDecision Decide(const PlacementQuery& query, AblationConfig config) override {
    const auto start = Clock::now();
    const PlacementQuery visible = VisibleQuery(query, config);
    const auto locations = ChoosableLocations(visible);
    if (locations.empty()) return Failed(name(), "no candidates and no located object to choose from", start);
    const size_t k = std::uniform_int_distribution<size_t>(0, locations.size() - 1)(rng_);
    return DecisionAt(name(), visible, locations[k], "none (uniform choice)", "drawn at random", start);
  }

 private:
  std::mt19937_64 rng_;
};

class MajorityReasoner : public Reasoner {
 public:
  std::string_view name() const override { return "majority"; }
  PlacementDecision Decide(const PlacementQuery& query, AblationConfig config) override {
    const auto start = Clock::now();
    const PlacementQuery visible = VisibleQuery(query, config);
    const auto& objects = visible.current_objects.empty() ? visible.history : visible.current_objects;
    std::map<std::string, int> count;
    for (const auto& o : objects) {
      if (!o.location.empty()) ++count[o.location];
    }
    std::vector<std::string> order = visible.candidates;
    for (const auto& [l, _] : count) {
      if (std::find(order.begin(), order.end(), l) == order.end()) order.push_back(l);
    }
    std::string best;
    for (const auto& l : order) {
      if (!visible.candidates.empty() && std::find(visible.candidates.begin(), visible.candidates.end(), l) == visible.candidates.end()) continue;
      if (count[l] > 0 && (best.empty() || count[l] > count[best])) best = l;
    }
    if (best.empty()) return Failed(name(), "no located object to count", start);
    return DecisionAt(name(), visible, best, "most things are kept at " + best,
                      best + " holds " + std::to_string(count[best]) + " of " + std::to_string(objects.size()) + " objects", start);
  }
};

}  // namespace

std::unique_ptr<Reasoner> MakeOracleReasoner(GroundTruthFn truth) { return std::make_unique<OracleReasoner>(std::move(truth)); }
std::unique_ptr<Reasoner> MakeRandomReasoner(uint64_t seed) { return std::make_unique<RandomReasoner>(seed); }
std::unique_ptr<Reasoner> MakeMajorityReasoner() { return std::make_unique<MajorityReasoner>(); }

const std::vector<std::string>& BaselineNames() {
  static const std::vector<std::string> kNames = {"oracle", "random", "majority"};
  return kNames;
}

}  // namespace hitf::reasoning
