// The embedded reasoner's parts, in the order Decide runs them: features of an object, the
// evidence, each family's reliability (the inferred organizing logic), the scores of the
// locations, the choice, the neighbour and the explanation. Private to src/reasoning; the unit
// tests exercise each step.
//
// Every evidence object (unique by name and visible tags) sits at its usual location. An object
// has features in families: identity (name and tags), semantic (WordNet hypernyms of the senses
// of its head noun that fit the scene's domains, and at a lower weight those of the nouns in
// front of the head: "keyboard" in "keyboard brush"), gloss, the topic bag (the name's own words
// and the content words of the WordNet definitions of those senses and of their direct
// hypernyms), and one family per attribute (color, shape, material, from tags or from the words
// in front of the name; sizes and states have their own).
//
// For a family f and location l, the support S_f(l) comes from m-estimates over the new object's
// features x in f: (n(x, l) + m * prior(l)) / (n(x) + m), with n counting evidence objects. The best
// feature speaks for a taxonomy or an attribute; every shared feature votes for the topic bag.
// Each family's reliability r_f is its leave-one-object-out accuracy on the evidence, shrunk
// toward a prior and rescaled above chance. The chosen location maximizes
// sum_f r_f * (S_f(l) - prior(l)).
#pragma once

#include <array>
#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <unordered_map>
#include <vector>

#include "reasoning/internal/lexicon.h"
#include "reasoning/reasoning.h"

namespace hitf::reasoning::internal {

/// How the words in front of a name are read: colour and material words (the attribute head's
/// vocabulary with its synonyms), size and state words (assets/vocab/modifiers.json).
struct ModifierVocabulary {
  std::map<std::string, std::string> colors;     // word -> colour name
  std::map<std::string, std::string> materials;  // word -> material name
  std::set<std::string> sizes, states;
  /// The shipped vocabulary; InputError naming the file if assets/vocab is malformed.
  static ModifierVocabulary Load();
};

/// A feature: (family, value) packed in 64 bits; values are interned strings or synset offsets.
using Feature = uint64_t;

/// An object's features, sorted (so grouped by family), each with a weight in (0, 1].
struct ObjectFeatures {
  std::vector<Feature> features;
  std::vector<double> weights;  // 1; a synset: its depth relative to the object's deepest (x 0.3 from a modifier noun)
};

/// Which noun senses of a name's head count: bit i for sense i (WordNet's order), the last bit
/// for every sense past 63.
using SenseMask = uint64_t;
constexpr SenseMask kAllSenses = ~SenseMask(0);

/// How a family's features speak for a location: the best single feature (taxonomies and
/// attributes), or the mean of every shared feature (a bag of words).
enum class Vote { kBest, kMean };

/// The features of names and tags: families and values interned, WordNet read through the
/// lexicon, results cached per (name, tags). One thread at a time.
class FeatureSpace {
 public:
  FeatureSpace(std::shared_ptr<Lexicon> lexicon, ModifierVocabulary vocabulary);
  /// The features of an object with the head's `senses`, cached per (normalized name, tags,
  /// senses) for the space's lifetime (the reference stays valid while it lives). Identity does
  /// not depend on the senses.
  const ObjectFeatures& Of(const std::string& name, const std::map<std::string, std::string>& tags, SenseMask senses = kAllSenses);
  /// The domain (WordNet lexicographer file) of each noun sense of the name's head; empty when
  /// WordNet lacks it.
  const std::vector<int>& SenseDomains(const std::string& name);
  /// The family's id (interned on first use; a tag key is a family of its own).
  uint32_t Family(const std::string& name);
  size_t families() const { return family_names_.size(); }
  const std::string& FamilyName(uint32_t family) const { return family_names_[family]; }
  /// The accuracy a family is assumed to have before the evidence says otherwise.
  double FamilyPrior(uint32_t family) const { return family_priors_[family]; }
  Vote FamilyVote(uint32_t family) const { return family_votes_[family]; }
  uint32_t identity() const { return 0; }
  static uint32_t FamilyOf(Feature f) { return uint32_t(f >> 32); }
  /// How specific a synset feature is (its depth in WordNet); 0 for other features.
  size_t Specificity(Feature f);
  /// What two objects sharing `f` have in common, for the rationale ("both are kinds of pen").
  std::string Describe(Feature f);
  /// A family as the analysis names it ("kind of object").
  static std::string FamilyLabel(const std::string& family);

 private:
  uint32_t Value(const std::string& value);
  static Feature Pack(uint32_t family, uint32_t value) { return (uint64_t(family) << 32) | value; }
  std::string ModifierFamily(const std::string& word, std::string& value);
  std::string BaseForm(const std::string& word);  // a word's noun lemma ("pens" -> "pen"), else the word
  /// The features of the words in front of the head noun and of the head noun's own words, into
  /// `features`; a modifier's family that a tag gives (`tag_families`) is left to the tag.
  void AddNameWords(const LexicalEntry& entry, const std::set<std::string>& tag_families, std::map<Feature, double>& features);
  std::shared_ptr<Lexicon> lexicon_;
  ModifierVocabulary vocabulary_;
  std::unordered_map<std::string, uint32_t> family_ids_, value_ids_;
  std::vector<std::string> family_names_, value_names_;
  std::vector<double> family_priors_;
  std::vector<Vote> family_votes_;
  std::unordered_map<std::string, std::unique_ptr<ObjectFeatures>> cache_;
  std::unordered_map<std::string, std::string> modifier_cache_;
};

/// One object of the evidence at its usual location.
struct EvidenceObject {
  std::string name;
  std::map<std::string, std::string> tags;  // visible tags only
  size_t home = 0;                          // index into Evidence::locations
  bool from_history = false;
  const ObjectFeatures* features = nullptr;
};

/// The domains of a scene: per WordNet lexicographer file (noun.artifact, noun.food, ...; WordNet
/// 3.0 has 45), how many of its objects have a sense there (an object's distinct domains share
/// one vote).
constexpr size_t kDomains = 64;
using DomainCounts = std::array<double, kDomains>;
/// Adds (sign +1) or removes (-1) one object's vote.
void CountDomains(const std::vector<int>& sense_domains, double sign, DomainCounts& counts);
/// The senses of a head that fit the scene: those whose domain has at least half the share of the
/// best-fitting sense's domain in `scene`; every sense when none fits at all. (A "box" on a desk
/// is the container, not the shrub; a "mouse" beside a keyboard is the device.) With
/// `scene_has_own_vote`, the object's own vote is left out of `scene` first.
SenseMask FittingSenses(const std::vector<int>& sense_domains, const DomainCounts& scene, bool scene_has_own_vote = false);

/// Step 1: what the config may see, as objects at locations.
struct Evidence {
  std::vector<EvidenceObject> objects;
  std::vector<std::string> locations;  // where evidence objects are, then the candidates without any
  size_t evidence_locations = 0;
  std::vector<double> prior;           // per location: (objects there + 1) / (objects + locations)
  std::vector<int> objects_at;         // per location
  DomainCounts domains;                // of the evidence objects (each object's senses are those that fit the others)
};
/// The evidence of a visible query: the history's objects (when `history` is given: S3) at their
/// most frequent location, then the desk's objects that the history does not know, where they are.
/// The history is the user's own record, while the desk may show someone else's arrangement.
/// `history` is read with VisibleQuery's tag rule (non-attribute tags skipped).
Evidence GatherEvidence(const PlacementQuery& visible, const std::vector<ObjectView>* history, FeatureSpace& space);

/// The counts n(x) and n(x, l) of every feature of the evidence.
struct FeatureCounts {
  size_t locations = 0;
  std::unordered_map<Feature, uint32_t> slot_of;
  std::vector<double> total;                 // per slot: n(x)
  std::vector<double> at;                    // per slot and location: n(x, l) at slot * locations + l
  std::vector<std::vector<uint32_t>> slots;  // per evidence object: the slot of each of its features
};
FeatureCounts CountFeatures(const Evidence& evidence);
/// The same into `counts`, whose memory is reused (a reasoner keeps one across decisions).
void CountFeatures(const Evidence& evidence, FeatureCounts& counts);

/// The support of every location from one family's features of an object, written to `support`;
/// returns the feature that carries each location (0 where none is shared there). `held_out`
/// (an evidence object's home, with its own features) leaves that object out of the counts.
/// False when none of the features is shared with the evidence.
bool FamilySupport(const ObjectFeatures& object, size_t begin, size_t end, const std::vector<uint32_t>* held_out_slots,
                   std::optional<size_t> held_out_home, const FeatureCounts& counts, const std::vector<double>& prior,
                   Vote vote, FeatureSpace& space, std::vector<double>& support, std::vector<Feature>& carrier);

/// Step 2: how well each family predicts where the evidence objects are (leave one object out).
struct FamilyReliability {
  std::vector<double> credit, evaluated;  // per family: right predictions and tries
  std::vector<double> reliability;        // per family: accuracy shrunk to the prior, rescaled above chance, >= 0
};
FamilyReliability EstimateReliability(const Evidence& evidence, const FeatureCounts& counts, FeatureSpace& space);

/// Step 3: the new object's score per location, and each family's part in it.
struct LocationScores {
  std::vector<double> score;                 // per location
  std::vector<std::vector<double>> lift;     // per family and location: S_f(l) - prior(l)
  std::vector<std::vector<Feature>> carrier; // per family and location: the feature that carried it
};
LocationScores ScoreLocations(const ObjectFeatures& query, const Evidence& evidence, const FeatureCounts& counts,
                              const FamilyReliability& reliability, FeatureSpace& space);

/// Step 4: the best-scoring location among the candidates (all when none are given); ties go to
/// the larger prior, then to the one first among the candidates (else in Evidence::locations).
/// An error when no candidate holds evidence.
struct Choice {
  std::optional<size_t> location;
  std::string error;
};
Choice ChooseLocation(const LocationScores& scores, const Evidence& evidence, const std::vector<std::string>& candidates);

/// The family that contributed most to the chosen location (identity when none did).
uint32_t DecidingFamily(const LocationScores& scores, const FamilyReliability& reliability, size_t location);

/// Step 5: the object to place next to: the anchor at the chosen location most like the new
/// object (anchors: the desk, else the history's objects), else the evidence object there.
std::string ChooseNeighbour(const ObjectFeatures& query, size_t location, Feature carrier, const std::vector<ObjectView>& anchors,
                            const Evidence& evidence, const FamilyReliability& reliability, FeatureSpace& space);

/// Step 6: the analysis and rationale lines.
struct Explanation {
  std::string analysis, rationale;
};
Explanation Explain(const std::string& new_object, size_t location, const std::string& next_to, const Evidence& evidence,
                    const LocationScores& scores, const FamilyReliability& reliability, FeatureSpace& space);

}  // namespace hitf::reasoning::internal
