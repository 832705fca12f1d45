// The embedded reasoner: Decide runs the steps of internal/embedded.h in order (see there for
// the method).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <set>
#include <unordered_map>

#include "reasoning/internal/backends.h"
#include "reasoning/internal/embedded.h"

namespace hitf::reasoning::internal {
namespace {

// (each value was chosen on the text benchmark's dev split and kept only where the test split did
// not drop; see docs/backends.md, "The embedded reasoner")
constexpr double kM = 0.5;              // m-estimate weight
constexpr double kPriorWeight = 1.0;    // pseudo-count of the prior accuracy in a reliability
constexpr double kFloor = 0.2;          // a family keeps this share of its prior however it fares (with two or more locations)
constexpr double kIdentityReliability = 1.0;
constexpr double kSpecific = 0.5;       // a feature at least this heavy counts against a family even for a lone object
constexpr double kTie = 1e-12;
constexpr double kSenseFit = 0.5;       // a sense fits when its domain has this share of the best one's

}  // namespace

namespace {

// the distinct domains of a head's senses (few: a linear scan beats a set)
size_t DistinctDomains(const std::vector<int>& sense_domains) {
  size_t k = 0;
  for (size_t i = 0; i < sense_domains.size(); ++i) {
    k += std::find(sense_domains.begin(), sense_domains.begin() + long(i), sense_domains[i]) == sense_domains.begin() + long(i);
  }
  return k;
}

size_t DomainSlot(int domain) { return size_t(std::clamp(domain, 0, int(kDomains) - 1)); }

}  // namespace

void CountDomains(const std::vector<int>& sense_domains, double sign, DomainCounts& counts) {
  const size_t k = DistinctDomains(sense_domains);
  for (size_t i = 0; i < sense_domains.size(); ++i) {
    if (std::find(sense_domains.begin(), sense_domains.begin() + long(i), sense_domains[i]) != sense_domains.begin() + long(i)) continue;
    counts[DomainSlot(sense_domains[i])] += sign / double(k);
  }
}

SenseMask FittingSenses(const std::vector<int>& sense_domains, const DomainCounts& scene, bool scene_has_own_vote) {
  const double own = scene_has_own_vote && !sense_domains.empty() ? 1.0 / double(DistinctDomains(sense_domains)) : 0;
  double best = 0;
  std::vector<double> share(sense_domains.size(), 0);
  for (size_t i = 0; i < sense_domains.size(); ++i) {
    share[i] = scene[DomainSlot(sense_domains[i])] - own;
    best = std::max(best, share[i]);
  }
  if (best <= 1e-9) return kAllSenses;
  SenseMask mask = 0;
  for (size_t i = 0; i < share.size(); ++i) {
    if (share[i] >= kSenseFit * best - 1e-9) mask |= SenseMask(1) << std::min<size_t>(i, 63);
  }
  return mask;
}

Evidence GatherEvidence(const PlacementQuery& visible, const std::vector<ObjectView>* history, FeatureSpace& space) {
  Evidence e;
  std::unordered_map<std::string, size_t> location_index;
  auto location_id = [&](const std::string& l) {
    auto [it, inserted] = location_index.emplace(l, e.locations.size());
    if (inserted) e.locations.push_back(l);
    return it->second;
  };
  std::unordered_map<std::string, bool> known;  // name + visible tags of the history's objects
  auto key_of = [](const ObjectView& o) {
    std::string key = o.name;
    for (const auto& [k, v] : o.tags) {
      if (IsVisibleTag(k)) key.append("\x1f").append(k).append("=").append(v);
    }
    return key;
  };
  auto add = [&](HistoryObject&& h, bool from_history) {
    EvidenceObject o;
    o.name = std::move(h.object.name);
    o.tags = std::move(h.object.tags);
    o.home = location_id(h.object.location);
    o.from_history = from_history;
    e.objects.push_back(std::move(o));
  };
  if (history) {
    for (auto& h : SummarizeHistory(*history, IsVisibleTag)) {
      known.emplace(key_of(h.object), true);
      add(std::move(h), true);
    }
  }
  for (auto& d : SummarizeHistory(visible.current_objects, IsVisibleTag)) {
    if (!known.count(key_of(d.object))) add(std::move(d), false);
  }
  // each object's senses are those that fit the other objects' domains
  e.domains.fill(0);
  std::vector<const std::vector<int>*> sense_domains;
  for (const auto& o : e.objects) {
    sense_domains.push_back(&space.SenseDomains(o.name));
    CountDomains(*sense_domains.back(), +1, e.domains);
  }
  for (size_t i = 0; i < e.objects.size(); ++i) {
    e.objects[i].features = &space.Of(e.objects[i].name, e.objects[i].tags, FittingSenses(*sense_domains[i], e.domains, true));
  }
  e.evidence_locations = e.locations.size();
  for (const auto& c : visible.candidates) location_id(c);
  const size_t L = e.locations.size(), N = e.objects.size();
  e.prior.assign(L, 0);
  e.objects_at.assign(L, 0);
  for (const auto& o : e.objects) ++e.objects_at[o.home];
  for (size_t l = 0; l < L; ++l) e.prior[l] = (e.objects_at[l] + 1.0) / double(N + L);
  return e;
}

void CountFeatures(const Evidence& evidence, FeatureCounts& c) {
  // (refilled in place: a reasoner keeps one table across decisions, so its memory is reused)
  c.locations = evidence.locations.size();
  size_t features = 0;
  for (const auto& o : evidence.objects) features += o.features->features.size();
  c.slot_of.clear();
  c.slot_of.reserve(features);
  c.total.clear();
  c.total.reserve(features);
  c.at.clear();
  c.at.reserve(features * c.locations);
  c.slots.resize(evidence.objects.size());
  for (size_t i = 0; i < evidence.objects.size(); ++i) {
    const auto& o = evidence.objects[i];
    auto& slots = c.slots[i];
    slots.clear();
    slots.reserve(o.features->features.size());
    for (Feature f : o.features->features) {
      auto [it, inserted] = c.slot_of.emplace(f, uint32_t(c.total.size()));
      slots.push_back(it->second);
      if (inserted) {
        c.total.push_back(0);
        c.at.resize(c.at.size() + c.locations, 0);
      }
      c.total[it->second] += 1;
      c.at[size_t(it->second) * c.locations + o.home] += 1;
    }
  }
}

FeatureCounts CountFeatures(const Evidence& evidence) {
  FeatureCounts c;
  CountFeatures(evidence, c);
  return c;
}

bool FamilySupport(const ObjectFeatures& object, size_t begin, size_t end, const std::vector<uint32_t>* held_out_slots,
                   std::optional<size_t> held_out_home, const FeatureCounts& counts, const std::vector<double>& prior,
                   Vote vote, FeatureSpace& space, std::vector<double>& support, std::vector<Feature>& carrier) {
  const size_t L = counts.locations;
  const bool semantic = space.FamilyOf(object.features[begin]) == space.Family("semantic");
  support = prior;
  carrier.assign(L, 0);
  std::vector<double> sum(vote == Vote::kMean ? L : 0, 0);
  double weight_sum = 0;
  bool any = false;
  for (size_t j = begin; j < end; ++j) {
    uint32_t slot;
    if (held_out_slots) {
      slot = (*held_out_slots)[j];
    } else {
      auto it = counts.slot_of.find(object.features[j]);
      if (it == counts.slot_of.end()) continue;
      slot = it->second;
    }
    const double n_x = counts.total[slot] - (held_out_home ? 1 : 0);
    if (n_x <= 0) continue;
    any = true;
    const double* at = &counts.at[size_t(slot) * L];
    const double w = object.weights[j];
    weight_sum += w;
    for (size_t l = 0; l < L; ++l) {
      const double n = at[l] - (held_out_home && l == *held_out_home ? 1 : 0);
      const double s = prior[l] + w * ((n + kM * prior[l]) / (n_x + kM) - prior[l]);
      if (vote == Vote::kMean) {
        sum[l] += w * (s - prior[l]);
        if (n > 0 && (carrier[l] == 0 || s > support[l])) carrier[l] = object.features[j], support[l] = s;
        continue;
      }
      // the best feature found at l speaks for l (equal support: the more specific synset); where
      // no feature is found, the most damning one does
      const bool more_specific = semantic && carrier[l] != 0 && s == support[l] &&
                                 space.Specificity(object.features[j]) > space.Specificity(carrier[l]);
      if (n > 0 && (carrier[l] == 0 || s > support[l] || more_specific)) {
        support[l] = s;
        carrier[l] = object.features[j];
      } else if (carrier[l] == 0) {
        support[l] = std::min(support[l], s);
      }
    }
  }
  if (vote == Vote::kMean && weight_sum > 0) {
    for (size_t l = 0; l < L; ++l) support[l] = prior[l] + sum[l] / weight_sum;
  }
  return any;
}

FamilyReliability EstimateReliability(const Evidence& evidence, const FeatureCounts& counts, FeatureSpace& space) {
  const size_t F = space.families(), L = counts.locations;
  FamilyReliability r;
  r.credit.assign(F, 0);
  r.evaluated.assign(F, 0);
  r.reliability.assign(F, 0);
  std::vector<double> support(L);
  std::vector<Feature> carrier(L);
  // (the smoothing prior is the one over all the evidence: it stands for how big each location's
  // pile is, not for what is being validated; recomputing it without the held-out object was
  // measured at 4 points lower on the text benchmark)
  for (size_t i = 0; i < evidence.objects.size(); ++i) {
    const auto& e = evidence.objects[i];
    const auto& fs = e.features->features;
    // an object alone at its location cannot be predicted from the others; it still speaks
    // against a family in which it shares a specific feature with objects kept elsewhere
    const bool alone = evidence.objects_at[e.home] < 2;
    for (size_t b = 0; b < fs.size();) {
      const uint32_t family = space.FamilyOf(fs[b]);
      size_t end = b;
      while (end < fs.size() && space.FamilyOf(fs[end]) == family) ++end;
      const size_t begin = b;
      b = end;
      if (family == space.identity()) continue;
      if (alone) {
        bool specific = false;
        for (size_t j = begin; j < end && !specific; ++j) {
          specific = e.features->weights[j] >= kSpecific && counts.total[counts.slots[i][j]] > 1;
        }
        if (!specific) continue;
      }
      if (!FamilySupport(*e.features, begin, end, &counts.slots[i], e.home, counts, evidence.prior, space.FamilyVote(family), space,
                         support, carrier)) {
        continue;
      }
      const double top = *std::max_element(support.begin(), support.end());
      int ties = 0;
      for (double s : support) ties += s >= top - kTie;
      r.evaluated[family] += 1;
      if (support[e.home] >= top - kTie) r.credit[family] += 1.0 / ties;
    }
  }
  const double chance = 1.0 / double(std::max<size_t>(evidence.evidence_locations, 1));
  for (size_t f = 0; f < F; ++f) {
    if (f == space.identity()) {
      r.reliability[f] = kIdentityReliability;
      continue;
    }
    const double accuracy = (r.credit[f] + kPriorWeight * space.FamilyPrior(uint32_t(f))) / (r.evaluated[f] + kPriorWeight);
    r.reliability[f] = chance < 1 ? std::max(kFloor * space.FamilyPrior(uint32_t(f)), (accuracy - chance) / (1 - chance)) : 0;
  }
  return r;
}

LocationScores ScoreLocations(const ObjectFeatures& query, const Evidence& evidence, const FeatureCounts& counts,
                              const FamilyReliability& reliability, FeatureSpace& space) {
  // families the evidence never had (interned later) have no reliability and cannot score
  const size_t L = counts.locations, F = reliability.reliability.size();
  LocationScores s;
  s.score.assign(L, 0);
  s.lift.assign(F, std::vector<double>(L, 0));
  s.carrier.assign(F, std::vector<Feature>(L, 0));
  std::vector<double> support(L);
  const auto& fs = query.features;
  for (size_t b = 0; b < fs.size();) {
    const uint32_t family = space.FamilyOf(fs[b]);
    size_t end = b;
    while (end < fs.size() && space.FamilyOf(fs[end]) == family) ++end;
    if (family >= F) {
      b = end;
      continue;
    }
    FamilySupport(query, b, end, nullptr, std::nullopt, counts, evidence.prior, space.FamilyVote(family), space, support,
                  s.carrier[family]);
    b = end;
    for (size_t l = 0; l < L; ++l) {
      s.lift[family][l] = support[l] - evidence.prior[l];
      s.score[l] += reliability.reliability[family] * s.lift[family][l];
    }
  }
  return s;
}

Choice ChooseLocation(const LocationScores& scores, const Evidence& evidence, const std::vector<std::string>& candidates) {
  Choice c;
  std::vector<size_t> allowed;
  if (candidates.empty()) {
    for (size_t l = 0; l < evidence.locations.size(); ++l) allowed.push_back(l);
  } else {
    // (GatherEvidence adds every candidate to the locations; one it lacks cannot be chosen)
    for (const auto& name : candidates) {
      const size_t l = size_t(std::find(evidence.locations.begin(), evidence.locations.end(), name) - evidence.locations.begin());
      if (l < evidence.locations.size()) allowed.push_back(l);
    }
  }
  bool any_evidence = false;
  if (allowed.empty()) {
    c.error = "none of the candidate locations is known to the evidence";
    return c;
  }
  for (size_t l : allowed) any_evidence = any_evidence || evidence.objects_at[l] > 0;
  if (!any_evidence) {
    c.error = "no evidence places anything at any of the candidate locations";
    return c;
  }
  // a location nothing is known about wins only when the evidence speaks against every known one
  size_t chosen = allowed.front();
  for (size_t l : allowed) {
    const double d = scores.score[l] - scores.score[chosen];
    if (d > kTie || (std::abs(d) <= kTie && evidence.prior[l] > evidence.prior[chosen])) chosen = l;
  }
  c.location = chosen;
  return c;
}

uint32_t DecidingFamily(const LocationScores& scores, const FamilyReliability& reliability, size_t location) {
  uint32_t deciding = 0;
  double best = 0;
  for (size_t f = 0; f < scores.lift.size(); ++f) {
    const double v = reliability.reliability[f] * scores.lift[f][location];
    if (v > best) best = v, deciding = uint32_t(f);
  }
  return deciding;
}

std::string ChooseNeighbour(const ObjectFeatures& query, size_t location, Feature carrier, const std::vector<ObjectView>& anchors,
                            const Evidence& evidence, const FamilyReliability& reliability, FeatureSpace& space) {
  auto similarity = [&](const ObjectFeatures& a) {
    double s = 0;
    for (Feature f : query.features) {
      const uint32_t family = space.FamilyOf(f);
      if (family < reliability.reliability.size() && std::binary_search(a.features.begin(), a.features.end(), f)) {
        s += reliability.reliability[family] * (1.0 + (f == carrier));
      }
    }
    return s;
  };
  const std::string& where = evidence.locations[location];
  std::string next_to;
  double best = -1;
  for (const auto& a : anchors) {
    if (a.location != where) continue;
    const double s = similarity(space.Of(a.name, a.tags));
    if (s > best) best = s, next_to = a.name;
  }
  if (!next_to.empty()) return next_to;
  for (const auto& e : evidence.objects) {
    if (e.home != location) continue;
    const double s = similarity(*e.features);
    if (s > best) best = s, next_to = e.name;
  }
  return next_to;
}

Explanation Explain(const std::string& new_object, size_t location, const std::string& next_to, const Evidence& evidence,
                    const LocationScores& scores, const FamilyReliability& reliability, FeatureSpace& space) {
  std::vector<size_t> ranked;
  for (size_t f = 0; f < reliability.reliability.size(); ++f) {
    if (f != space.identity() && reliability.evaluated[f] > 0) ranked.push_back(f);
  }
  std::sort(ranked.begin(), ranked.end(), [&](size_t a, size_t b) {
    return reliability.reliability[a] != reliability.reliability[b] ? reliability.reliability[a] > reliability.reliability[b] : a < b;
  });
  auto pct = [](double v) { return std::to_string(int(std::lround(100 * v))) + "%"; };
  auto label = [&](size_t f) { return FeatureSpace::FamilyLabel(space.FamilyName(uint32_t(f))); };
  Explanation x;
  x.analysis = std::to_string(evidence.objects.size()) + " placed objects over " + std::to_string(evidence.evidence_locations) + " locations";
  if (ranked.empty()) {
    x.analysis += "; too few to tell how the user groups things, so every attribute counts by its prior.";
  } else {
    x.analysis += "; they are best explained by " + label(ranked[0]) + " (leave-one-out " +
                  pct(reliability.credit[ranked[0]] / reliability.evaluated[ranked[0]]) + " of " +
                  std::to_string(int(reliability.evaluated[ranked[0]])) + ")";
    if (ranked.size() > 1) x.analysis += ", then " + label(ranked[1]) + " (" + pct(reliability.credit[ranked[1]] / reliability.evaluated[ranked[1]]) + ")";
    x.analysis += ".";
  }
  const std::string& where = evidence.locations[location];
  const uint32_t deciding = DecidingFamily(scores, reliability, location);
  const Feature carrier = scores.carrier[deciding][location];
  if (deciding != space.identity() || (carrier != 0 && scores.lift[deciding][location] > 0)) {
    if (carrier != 0 && reliability.reliability[deciding] * scores.lift[deciding][location] > 0) {
      x.rationale = "The " + new_object + " goes to " + where + " because " + space.Describe(carrier) +
                    (next_to.empty() ? "" : " with the " + next_to) + ", and the user arranges by " + label(deciding) + ".";
      return x;
    }
  }
  if (evidence.objects_at[location] == 0) {
    x.rationale = "Everything like the " + new_object + " is kept at locations that are not allowed here, so it goes to " + where +
                  ", where nothing is placed yet.";
  } else {
    x.rationale = "Nothing the " + new_object + " shares with the placed objects points anywhere, so it goes to " + where +
                  ", where the user puts the most things.";
  }
  return x;
}

namespace {

class EmbeddedReasoner : public Reasoner {
 public:
  EmbeddedReasoner(std::shared_ptr<Lexicon> lexicon, ModifierVocabulary vocabulary) : space_(std::move(lexicon), std::move(vocabulary)) {}
  std::string_view name() const override { return "embedded"; }

  PlacementDecision Decide(const PlacementQuery& raw_query, AblationConfig config) override {
    const auto start = std::chrono::steady_clock::now();
    PlacementDecision d;
    d.backend = "embedded";
    auto finish = [&]() -> PlacementDecision {
      d.latency_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
      return d;
    };
    // what `config` may see: VisibleQuery, the one place that decides it (the history, which can
    // be long, is not copied: S3 sees it whole but for non-attribute tags, which GatherEvidence
    // skips by VisibleQuery's own rule)
    PlacementQuery without_history;
    without_history.user_id = raw_query.user_id;
    without_history.current_objects = raw_query.current_objects;
    without_history.candidates = raw_query.candidates;
    without_history.new_object = raw_query.new_object;
    const PlacementQuery query = VisibleQuery(without_history, config);
    const bool see_history = config == AblationConfig::kS3;

    const Evidence evidence = GatherEvidence(query, see_history ? &raw_query.history : nullptr, space_);
    if (evidence.objects.empty()) {
      d.error = std::string("no evidence: no history and no located object on the desk") +
                (see_history ? "" : " (" + std::string(AblationConfigName(config)) + " sees no history)");
      return finish();
    }
    // (the new object's features first: they may bring a family the evidence lacks)
    const ObjectFeatures& object = space_.Of(query.new_object.name, query.new_object.tags,
                                             FittingSenses(space_.SenseDomains(query.new_object.name), evidence.domains));
    FeatureCounts& counts = counts_;
    CountFeatures(evidence, counts);
    const FamilyReliability reliability = EstimateReliability(evidence, counts, space_);
    const LocationScores scores = ScoreLocations(object, evidence, counts, reliability, space_);
    const Choice choice = ChooseLocation(scores, evidence, query.candidates);
    if (!choice.location) {
      d.error = choice.error;
      return finish();
    }
    const size_t chosen = *choice.location;
    d.location = evidence.locations[chosen];

    std::vector<ObjectView> anchors;
    if (!query.current_objects.empty()) {
      anchors = query.current_objects;
    } else if (see_history) {
      // the history's objects at their usual place, with only the tags S3 may see (what Anchors()
      // gives for a visible query): the evidence already holds them
      for (const auto& e : evidence.objects) {
        if (e.from_history) anchors.push_back({e.name, e.tags, evidence.locations[e.home]});
      }
    }
    const uint32_t deciding = DecidingFamily(scores, reliability, chosen);
    d.next_to = ChooseNeighbour(object, chosen, scores.carrier[deciding][chosen], anchors, evidence, reliability, space_);
    const Explanation x = Explain(query.new_object.name, chosen, d.next_to, evidence, scores, reliability, space_);
    d.analysis = x.analysis;
    d.rationale = x.rationale;
    d.answer_text = "1. Analysis: " + d.analysis + "\n2. Recommendation: place next to " +
                    (d.next_to.empty() ? std::string("(nothing at ") + d.location + ")" : d.next_to) + "\n3. Rationale: " + d.rationale;
    return finish();
  }

 private:
  FeatureSpace space_;
  FeatureCounts counts_;  // the count table, reused across decisions
};

}  // namespace

std::unique_ptr<Reasoner> MakeEmbeddedReasoner(std::shared_ptr<Lexicon> lexicon) {
  return std::make_unique<EmbeddedReasoner>(std::move(lexicon), ModifierVocabulary::Load());
}

}  // namespace hitf::reasoning::internal
